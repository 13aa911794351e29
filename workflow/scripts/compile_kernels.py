"""Rule compile_kernels: compile one group of the compiled integrators (numba, cache=True) once,
before the jobs that integrate (granular_wsl.integrate.warm), on the paper's printed chain and
drive (data_ref/), undamped: the compiled code depends on the argument types only, so the
warm-up depends on no chain, scene or setting of the config (but the batch group's lane count)."""
from granular_wsl.integrate.warm import KERNEL_GROUPS, warm_up
from granular_wsl.physics.excitation import Chirp
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.problem import Problem

log = script_logger(snakemake)
p, inp = snakemake.params, snakemake.input
par = {k: float(v) for k, v in read_csv(inp.parameters).set_index("parameter")["value"].items()}
mat = Material(*(par[k] for k in ("density", "youngs_modulus", "poisson_ratio", "radius", "height")))
problem = Problem("paper", tuple(read_csv(inp.angles)["angle_deg"]), mat, par["precompression"],
                  Boundary(par["k_actuator"], par["k_wall"]), "approx", Model("hertz", None),
                  Chirp(1.0, par["chirp_f_start"], par["chirp_f_end"]), max_force_N=par["max_transmitted_force"])
chain, exc, model = problem.at(float(p.duration_s))
rows = warm_up(KERNEL_GROUPS[snakemake.wildcards.group], chain, exc, model, float(p.run_s), log=log.info,
               lanes=int(p.lanes))
write_csv(snakemake.output.table, {k: [r[k] for r in rows] for k in ("kernel", "first_call_s")})
