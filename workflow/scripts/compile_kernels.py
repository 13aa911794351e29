"""Rule compile_kernels: compile one group of the compiled integrators (numba, cache=True) once,
before the jobs that integrate, on the verification scene's chain (granular_wsl.integrate.warm)."""
from granular_wsl.integrate.warm import KERNEL_GROUPS, warm_up
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import verification_problem

log = script_logger(snakemake)
p = snakemake.params
chain, exc, model = verification_problem(p.scene, read_csv(snakemake.input.chain), p.eccentricity).at(p.duration_s)
rows = warm_up(KERNEL_GROUPS[snakemake.wildcards.group], chain, exc, model, float(p.run_s), log=log.info)
write_csv(snakemake.output.table, {k: [r[k] for r in rows] for k in ("kernel", "first_call_s")})
