"""Rule experiment_vs_simulation: WSL frequencies and localisation, experiment against simulation,
in the layout of the paper's Sec. IV A, with the paper's own numbers beside ours where the scene is
the paper's system (or names paper_ref), and the reason in column paper_comparison."""
import pandas as pd

from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies import experiment as ex

log = script_logger(snakemake)
ref = ex.paper_reference(read_csv(snakemake.input.paper))
frames = []
for scene, sim_csv, exp_csv in zip(snakemake.params.scenes, snakemake.input.sim, snakemake.input.exp):
    exp = read_csv(exp_csv)
    paper = snakemake.params.paper_comparison[scene]  # the paper's numbers only beside the paper's system
    t = ex.comparison_table(ex.peaks_from_table(read_csv(sim_csv)), ex.peaks_from_table(exp),
                            ref if paper["applies"] else None, float(snakemake.params.match_rel_distance),
                            paper_comparison=paper["reason"])
    t.insert(0, "scene", scene)
    t.insert(1, "exp_source", snakemake.params.sources[scene])
    for col in ("recordings", "recordings_digest"):  # which files the experimental peaks came from
        t[col] = exp[col].iloc[0] if col in exp.columns and len(exp) else ""
    frames.append(t)
table = pd.concat(frames, ignore_index=True)
write_csv(snakemake.output.table, table)
log.info("\n%s", table.to_string())
