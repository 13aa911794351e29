"""Rules angle_tolerance_table / amplitude_sweep_table: gather a sweep's Paramspace points
into one tidy table, its summary and its figure (results/figures/sweep_<study>.png/.pdf)."""
import pandas as pd

from granular_wsl import plotting, study_figures
from granular_wsl.io import read_csv, write_csv
from granular_wsl.logs import script_logger
from granular_wsl.provenance import provenance
from granular_wsl.sweeps import summarise_amplitude, summarise_angle_tolerance

log = script_logger(snakemake)
study = snakemake.params.study
table = pd.concat([read_csv(p) for p in snakemake.input.parts], ignore_index=True)
if study == "angle_tolerance":
    table = table.sort_values(["half_width_deg", "seed", "method", "sample", "wsl"], kind="stable")
    summary = summarise_angle_tolerance(table)
    fig = study_figures.angle_tolerance_figure(table, float(snakemake.params.half_width_deg))
    title = "Angle tolerance of the WSL frequencies"
else:
    table = table.sort_values(["wsl", "amplitude_m"], kind="stable")
    summary = summarise_amplitude(table)
    fig = study_figures.amplitude_figure(table, summary)
    title = "WSL frequency and localisation against drive amplitude"
write_csv(snakemake.output.table, table.reset_index(drop=True))
write_csv(snakemake.output.summary, summary)
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(snakemake.params.settings), title)
log.info("%s: %d rows\n%s", study, len(table), summary.to_string())
