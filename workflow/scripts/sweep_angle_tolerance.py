"""Rule sweep_angle_tolerance: one batch of the angle-tolerance Monte Carlo (half-width, batch):
linear WSLs of its chains, the nonlinear model for every `nonlinear_every`-th chain in one
integrate.simulate_batch call (granular_wsl.studies.monte_carlo)."""
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.integrate import Solver
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.monte_carlo import mc_batch

log = script_logger(snakemake)
ph, sw, pt = snakemake.params.physics, snakemake.params.sweep, snakemake.params.point
idx = range(int(pt["first_sample"]), int(pt["stop_sample"]))
table = mc_batch(angles_deg=ph["angles_deg"], material=Material.from_config(ph["material"]),
                 precompression_N=float(ph["precompression_N"]), boundary=Boundary.from_config(ph["boundary"]),
                 half_width_deg=float(pt["half_width_deg"]), seed=int(pt["seed"]), indices=idx,
                 nonlinear_every=int(pt["nonlinear_every"]), amplitude_m=float(pt["nonlinear_amplitude_m"]),
                 model=Model("hertz", float(ph["damping_tau_s"])), solver=Solver.from_config(pt["solver"]),
                 fwhm_s=float(sw["gmsp_fwhm_s"]), ringdown_s=float(sw["ringdown_s"]),
                 eccentricity=ph["eccentricity"], criteria=WSLCriteria(**ph["wsl"]), lanes=int(pt["lanes"]))
write_csv(snakemake.output.table, table)
nl = table[table["method"] == "nonlinear"]
log.info("chains %d-%d: %d linear rows, %d nonlinear rows", idx.start, idx.stop - 1, len(table) - len(nl), len(nl))
if len(nl):
    log.info("nonlinear - linear WSL frequency, Hz:\n%s", nl.groupby("wsl")["nl_minus_linear_hz"].describe().to_string())
