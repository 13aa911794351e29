"""Rule calibration: synthetic recovery cases, then the paper's experimental WSLs under each
hypothesis (granular_wsl.studies.calibration.calibration_study) -> tables and figure."""
import pandas as pd

from granular_wsl import plotting
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.studies import calibration as cal
from granular_wsl.studies.sweeps import wsl_covariance

log = script_logger(snakemake)
ph, cfg = snakemake.params.physics, snakemake.params.calibration
model = cal.ChainModel(tuple(ph["angles_deg"]), Material.from_config(ph["material"]), float(ph["precompression_N"]),
                       Boundary.from_config(ph["boundary"]), ph["eccentricity"])
paper = read_csv(snakemake.input.paper)
measured = paper[paper["source"] == "experimental"].set_index("label")["freq_hz"].to_dict()
labels = list(cal.reference_for(model).labels)
cov = wsl_covariance(read_csv(snakemake.input.angle_table), float(cfg["angle_half_width_deg"]), labels)
study = cal.calibration_study(model, measured, cov, cfg)
write_csv(snakemake.output.table, pd.DataFrame(study.rows))
write_csv(snakemake.output.residuals, pd.DataFrame(study.residuals))
write_csv(snakemake.output.sensitivity, pd.DataFrame(study.sensitivity_rows))
fig = plotting.calibration_figure(study.labels, study.nominal_hz, study.measured_hz, study.sigma_hz, study.fits)
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(cfg), "Calibration of the WSL up-shifts")
log.info("angle-tolerance covariance (Hz^2):\n%s", cov)
log.info("\n%s", pd.DataFrame(study.rows)[["case", "sigma_model", "parameter", "fitted", "std", "chi2", "p_value",
                                             "verdict"]].to_string())
