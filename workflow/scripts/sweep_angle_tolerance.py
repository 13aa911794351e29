"""Rule sweep_angle_tolerance: one batch of the angle-tolerance Monte Carlo (half-width, batch):
linear WSLs of its chains, the nonlinear model for every `nonlinear_every`-th chain in one
integrate.simulate_batch call (granular_wsl.studies.monte_carlo)."""
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.integrate import Solver
from granular_wsl.physics.chain import ChainFactory
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.monte_carlo import NonlinearRuns, mc_batch

log = script_logger(snakemake)
ph, sw, pt = snakemake.params.physics, snakemake.params.sweep, snakemake.params.point
idx = range(int(pt["first_sample"]), int(pt["stop_sample"]))
factory = ChainFactory(Material.from_config(ph["material"]), float(ph["precompression_N"]),
                       Boundary.from_config(ph["boundary"]), ph["eccentricity"])
runs = NonlinearRuns(every=int(pt["nonlinear_every"]), amplitude_m=float(pt["nonlinear_amplitude_m"]),
                     model=Model("hertz", float(ph["damping_tau_s"])), solver=Solver.from_config(pt["solver"]),
                     fwhm_s=float(sw["gmsp_fwhm_s"]), ringdown_s=float(sw["ringdown_s"]), lanes=int(pt["lanes"]))
table = mc_batch(ph["angles_deg"], factory, float(pt["half_width_deg"]), int(pt["seed"]), idx, runs,
                 WSLCriteria(**ph["wsl"]))
write_csv(snakemake.output.table, table)
nl = table[table["method"] == "nonlinear"]
log.info("chains %d-%d: %d linear rows, %d nonlinear rows", idx.start, idx.stop - 1, len(table) - len(nl), len(nl))
if len(nl):
    log.info("nonlinear - linear WSL frequency, Hz:\n%s", nl.groupby("wsl")["nl_minus_linear_hz"].describe().to_string())
