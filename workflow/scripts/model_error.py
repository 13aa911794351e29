"""Rule model_error: what a scene's simplified model (linear contacts, no damping) costs against
Eq. (4) in full (granular_wsl.studies.model_error) -> results/model_error/<scene>.csv."""
import pandas as pd

from granular_wsl.pipeline.io import read_simulation, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.model_error import compare_models

log = script_logger(snakemake)
s, sa = read_simulation(snakemake.input.sim)
f, _ = read_simulation(snakemake.input.full)
table = pd.DataFrame([{"scene": snakemake.wildcards.scene, "model_contact": sa["model_contact"],
                       "damping_tau_s": sa["damping_tau_s"], **compare_models(s, f, snakemake.params.psd)}])
write_csv(snakemake.output.table, table)
log.info("\n%s", table.to_string())
