"""Rules angle_tolerance_table / amplitude_sweep_table: gather a sweep's Paramspace points
into one tidy table, its summary and its figure (results/figures/sweep_<study>.png/.pdf)."""
import pandas as pd

from granular_wsl import plotting
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.studies.monte_carlo import summarise_monte_carlo
from granular_wsl.studies.sweeps import summarise_amplitude

log = script_logger(snakemake)
study = snakemake.params.study
table = pd.concat([read_csv(p) for p in snakemake.input.parts], ignore_index=True)
if study == "angle_tolerance":
    table = table.sort_values(["half_width_deg", "seed", "method", "sample", "wsl"], kind="stable")
    summary = summarise_monte_carlo(table)
    fig = plotting.angle_tolerance_figure(table, float(snakemake.params.half_width_deg))
    title = "Angle tolerance of the WSL frequencies"
else:
    table = table.sort_values(["wsl", "amplitude_m"], kind="stable")
    summary = summarise_amplitude(table)
    fig = plotting.amplitude_figure(table, summary)
    title = "WSL frequency and localisation against drive amplitude"
write_csv(snakemake.output.table, table.reset_index(drop=True))
write_csv(snakemake.output.summary, summary)
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(snakemake.params.settings), title)
log.info("%s: %d rows\n%s", study, len(table), summary.to_string())
