"""Rule calibration: synthetic recovery cases, then the paper's experimental WSLs under each
hypothesis, with sigma = angle-tolerance spread (+) reading floor, and with the floor alone."""
import numpy as np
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
ref = cal.reference_for(model)
labels = list(ref.labels)
rows, resid = [], []
syn = cfg["synthetic"]
for case in syn["cases"]:
    y = cal.synthetic_measurement(model, case["truth"], ref, float(syn["noise_hz"]), int(syn["seed"]), case["observable"])
    sig = np.full(y.size, max(float(syn["noise_hz"]), 1e-3))
    res = cal.fit(model, y, sig, case["free"], ref, case["observable"], fixed={k: v for k, v in case["truth"].items()
                                                                               if k not in case["free"]})
    p, r = cal.result_rows(case["name"], "synthetic", f"noise {syn['noise_hz']:g} Hz", res, model, labels, case["truth"])
    rows += p
    resid += r

paper = read_csv(snakemake.input.paper)
exp = paper[paper["source"] == "experimental"].set_index("label").loc[labels, "freq_hz"].to_numpy(float)
ang = read_csv(snakemake.input.angle_table)
hw = float(cfg["angle_half_width_deg"])
cov_angle = wsl_covariance(ang, hw, labels)
floor = float(cfg["sigma_floor_hz"])
sigmas = {f"angle cov +-{hw:g} deg + {floor:g} Hz": cov_angle + floor**2 * np.eye(len(labels)),
          f"angle diag +-{hw:g} deg + {floor:g} Hz": np.sqrt(np.diag(cov_angle) + floor**2),
          f"{floor:g} Hz floor only": np.full(len(labels), floor)}
log.info("angle-tolerance covariance (Hz^2):\n%s", cov_angle)
fits = {}
for hyp in cfg["experiment"]["hypotheses"]:
    for sname, sig in sigmas.items():
        res = cal.fit(model, exp, sig, hyp["free"], ref)
        p, r = cal.result_rows(hyp["name"], "experiment", sname, res, model, labels)
        rows += p
        resid += r
        fits[(hyp["name"], sname)] = res

sens = cal.sensitivities(model, ref)
sens_rows = [{"observable": w, "parameter": n, "dlnf_dlnp": float(v[i]), "freq_nominal_hz": float(ref.freq_hz[i])}
             for n, v in sens.items() for i, w in enumerate(labels)]
write_csv(snakemake.output.table, pd.DataFrame(rows))
write_csv(snakemake.output.residuals, pd.DataFrame(resid))
write_csv(snakemake.output.sensitivity, pd.DataFrame(sens_rows))

s0 = list(sigmas)[0]
fig = plotting.calibration_figure(labels, ref.freq_hz, exp, np.sqrt(np.diag(sigmas[s0])), [
    (h["name"], fits[(h["name"], s0)].model_hz, fits[(h["name"], s0)].p_value) for h in cfg["experiment"]["hypotheses"]])
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(cfg), "Calibration of the WSL up-shifts")
log.info("\n%s", pd.DataFrame(rows)[["case", "sigma_model", "parameter", "fitted", "std", "chi2", "p_value", "verdict"]].to_string())
