"""Rule sweep_amplitude: one Paramspace point (WSL, drive) of the drive-amplitude study.
drive = amplitude / (linear estimate of the amplitude at which a contact first opens)."""
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.integrate import Solver
from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.analysis.wsl_tracking import wsl_reference
from granular_wsl.studies.sweeps import amplitude_point, opening_scale

log = script_logger(snakemake)
ph, sw, pt = snakemake.params.physics, snakemake.params.sweep, snakemake.params.point
chain = build_chain(ph["chain"], ph["angles_deg"], Material.from_config(ph["material"]),
                    float(ph["precompression_N"]), Boundary.from_config(ph["boundary"]), ph["eccentricity"])
ref = wsl_reference(chain, WSLCriteria(**ph["wsl"]))
model = Model("hertz", float(ph["damping_tau_s"]))
s = sw["solver"]
solver = Solver.from_config(s)
fwhm, ring = float(sw["gmsp_fwhm_s"]), float(sw["ringdown_s"])
scale = opening_scale(chain, ref, pt["wsl"], model, solver, fwhm, ring)
row = amplitude_point(chain, ref, pt["wsl"], float(pt["drive"]) * scale, model, solver, fwhm, ring)
row = {"drive": float(pt["drive"]), "opening_scale_m": scale, **row}
write_csv(snakemake.output.table, {k: [v] for k, v in row.items()})
log.info("%s", row)
