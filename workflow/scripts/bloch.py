"""Rule bloch: a scene's row of the BO table: localisation range and BO period beside the paper's
Fig. 5 claims (granular_wsl.studies.design.bloch_table_row) and, for a fitted design, the fit's
claim, objective, linearised range and period and what the scene used that the fit did not
(granular_wsl.studies.design_fit.fit_columns) -> results/bloch/<scene>.csv."""
import pandas as pd

from granular_wsl.physics.excitation import with_amplitude
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import chain_for_scene, excitation_shape
from granular_wsl.studies.design import BlochSettings, bloch_table_row
from granular_wsl.studies.design_fit import apply_fit, fit_columns

log = script_logger(snakemake)
p, inp = snakemake.params, snakemake.input
sc = p.scene
claims = read_csv(inp.claims).set_index("design")
sim, attrs = read_simulation(inp.sim)
table = read_csv(inp.chain)
design = apply_fit(p.design, read_csv(inp.fit), sc["chain"]) if "fit" in inp.keys() else p.design
claim = claims.loc[design["paper_claim"]] if design.get("paper_claim") in claims.index else None
exc = with_amplitude(excitation_shape(sc), float(attrs["amplitude_m"]))
row = bloch_table_row(sc["scene"], chain_for_scene(sc, table), exc, sim, BlochSettings.from_config(sc["bloch"]), design, claim,
                      attrs)
row.update(fit_columns(design, nonlinear=attrs.get("model_contact", "") != "linear"))
write_csv(snakemake.output.table, pd.DataFrame([row]))
log.info("%s: range %d-%d, T_B %.4g +- %.2g s, eigen %.4g s", sc["scene"], row["loc_first_particle"],
         row["loc_last_particle"], row["bo_period_s"], row["bo_period_uncertainty_s"], row["bo_period_eigen_s"])
