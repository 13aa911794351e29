"""Rule design_fit: the fit of a Fig. 5 design to the paper's claim: the least-mismatch feasible
row (meeting the design's select: constraints) of its search table, with the claim, the
linearised range and BO period and the grid's size (granular_wsl.studies.design_fit.design_fit_row)."""
import pandas as pd

from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.design_fit import design_fit_row

log = script_logger(snakemake)
p, name = snakemake.params, snakemake.wildcards.chain
claims = read_csv(snakemake.input.claims).set_index("design")
if p.design.get("paper_claim") not in claims.index:
    raise ValueError(f"designs.{name}.paper_claim: got {p.design.get('paper_claim')!r}, not a row of "
                     f"{snakemake.input.claims} (rows: {sorted(claims.index)}). Fix: name one of them.")
row = design_fit_row(name, p.design, read_csv(snakemake.input.table), claims.loc[p.design["paper_claim"]],
                     tuple(p.plan["fitted_keys"]), p.plan["search_design"],
                     read_csv(snakemake.input.parent_fit) if "parent_fit" in snakemake.input.keys() else None)
write_csv(snakemake.output.fit, pd.DataFrame([row]))
log.info("%s: fitted to %s: %s", name, row["fitted_to"], row)
