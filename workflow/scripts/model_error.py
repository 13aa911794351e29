"""Rule model_error: what a simplified model (linear contacts, no damping) costs against Eq. (4)."""
import pandas as pd

from granular_wsl.pipeline.io import read_simulation, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.model_error import compare_models

log = script_logger(snakemake)
rows = []
for name, simp, full in zip(snakemake.params.scenes, snakemake.input.sims, snakemake.input.full):
    s, sa = read_simulation(simp)
    f, fa = read_simulation(full)
    rows.append({"scene": name, "model_contact": sa["model_contact"], "damping_tau_s": sa["damping_tau_s"],
                 **compare_models(s, f, snakemake.params.psd[name])})
table = pd.DataFrame(rows)
write_csv(snakemake.output.table, table)
log.info("\n%s", table.to_string())
