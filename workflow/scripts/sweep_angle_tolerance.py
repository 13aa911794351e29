"""Rule sweep_angle_tolerance: one Paramspace point (half-width, seed) of the angle-tolerance
study: linear WSLs of `samples_per_seed` mis-set chains, a few of them also nonlinear."""
import pandas as pd

from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.integrate import Solver
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.sweeps import angle_tolerance_linear, angle_tolerance_nonlinear

log = script_logger(snakemake)
ph, sw, pt = snakemake.params.physics, snakemake.params.sweep, snakemake.params.point
common = dict(angles_deg=ph["angles_deg"], material=Material.from_config(ph["material"]),
              precompression_N=float(ph["precompression_N"]), boundary=Boundary.from_config(ph["boundary"]),
              half_width_deg=float(pt["half_width_deg"]), n_samples=int(pt["samples_per_seed"]),
              seed=int(pt["seed"]), eccentricity=ph["eccentricity"], criteria=WSLCriteria(**ph["wsl"]))
lin = angle_tolerance_linear(**common)
s = sw["solver"]
nl = angle_tolerance_nonlinear(**common, n_nonlinear=int(pt["nonlinear_per_seed"]),
                               amplitude_m=float(pt["nonlinear_amplitude_m"]),
                               model=Model("hertz", float(ph["damping_tau_s"])),
                               solver=Solver.from_config(s),
                               fwhm_s=float(sw["gmsp_fwhm_s"]), ringdown_s=float(sw["ringdown_s"]))
table = pd.concat([lin, nl], ignore_index=True)
write_csv(snakemake.output.table, table)
log.info("%d linear rows, %d nonlinear rows (%s)", len(lin), len(nl),
         nl["integrator"].iloc[0] if len(nl) else "none")
log.info("\n%s", lin.groupby("wsl")["rel_shift"].describe().to_string())
