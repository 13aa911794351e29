"""Rule design_search: grid of design parameters -> localisation range and BO period of each
(linearised chain, granular_wsl.studies.design.design_search_table), with the mismatch to the paper's claim."""
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.design import design_search_table

log = script_logger(snakemake)
p, name = snakemake.params, snakemake.wildcards.chain
claims = read_csv(snakemake.input.claims).set_index("design")
claim = claims.loc[p.design["paper_claim"]] if p.design.get("paper_claim") in claims.index else None
rows = design_search_table(name, p.design, Material.from_config(p.material), float(p.precompression_N),
                           Boundary.from_config(p.boundary), float(p.damping_tau_s), p.eccentricity, claim)
if claim is not None:
    log.info("%s: best of %d designs: %s", name, len(rows), rows.loc[rows["mismatch"].idxmin()].to_dict())
write_csv(snakemake.output.table, rows)
log.info("%s: %d designs, %d feasible", name, len(rows), int(rows["feasible"].sum()))
