"""Rules design_chain and design_fit: a Fig. 5 design's contact angles (inverse Eq. 2/6) -> its
chain table (granular_wsl.pipeline.designs.design_table), local band edges (Eq. 6) and eigenmodes
(Eq. 5). A fitted design's searched keys come from its fit: rule design_fit first writes the
least-mismatch feasible row of its search table (pipeline.designs.fit_table); a design derived
from it reads that file (results/tables/design_fit_<design>.csv)."""
import numpy as np

from granular_wsl.physics.chain import chain_from_table, local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.designs import design_table, fit_table
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.tables import eigenmodes_table
from granular_wsl.studies.design import DesignSpec, design_chain
from granular_wsl.studies.design_fit import apply_fit

log = script_logger(snakemake)
p, inp, out, name = snakemake.params, snakemake.input, snakemake.output, snakemake.wildcards.chain
fit = inp.get("fit")
if snakemake.rule == "design_fit":
    row = fit_table(name, p.design, read_csv(inp.table), read_csv(inp.claims).set_index("design"),
                    p.plan["fitted_keys"], p.plan["search_design"],
                    read_csv(inp.parent_fit) if "parent_fit" in inp.keys() else None, inp.claims)
    write_csv(out.fit, row)
    log.info("%s: fitted to %s: %s", name, row["fitted_to"][0], row.iloc[0].to_dict())
    fit = out.fit  # the chain is built from the fit as written, as for a design derived from it
settings = apply_fit(p.design, read_csv(fit), name) if fit else p.design
spec = DesignSpec.from_config(name, settings)
mat, bnd, F0 = Material.from_config(p.material), Boundary.from_config(p.boundary), float(p.precompression_N)
chain = design_chain(spec, mat, F0, bnd, p.eccentricity)
write_csv(out.chain, design_table(chain, spec, settings, mat, p.eccentricity))
write_csv(out.band_edges, local_band_edges(chain))
tab = read_csv(out.chain)  # the eigenmodes of the chain as its table records it (beta to 12 digits)
write_csv(out.eigenmodes, eigenmodes_table(eigenmodes(chain_from_table(name, tab["angle_deg"], tab["beta"],
                                                                         mat.mass, F0, bnd))))
log.info("design %s (%s, graded %s, resolution %s deg, %s): angles %s", name, spec.profile, spec.graded_contacts,
         spec.angle_resolution_deg, f"fitted, {fit}" if fit else "given in config", np.round(chain.angles_deg, 4).tolist())
