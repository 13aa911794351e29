"""Rule design_chain: contact angles of a Fig. 5 design (inverse Eq. 2/6) -> the chain table
(same columns as rule chain) and its local band edges (Eq. 6). A fitted design's searched keys
come from its fit file (results/tables/design_fit_<design>.csv), the others from the config."""
import numpy as np

from granular_wsl.physics.chain import chain_table, local_band_edges
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.design import DesignSpec, design_angles, design_chain
from granular_wsl.studies.design_fit import apply_fit, design_source

log = script_logger(snakemake)
p = snakemake.params
name = snakemake.wildcards.chain
fit = snakemake.input.get("fit")
settings = apply_fit(p.design, read_csv(fit), name) if fit else p.design
spec = DesignSpec.from_config(name, settings)
mat = Material.from_config(p.material)
F0 = float(p.precompression_N)
chain = design_chain(spec, mat, F0, Boundary.from_config(p.boundary), p.eccentricity)
exact = design_angles(spec, mat, F0, p.eccentricity, rounded=False)
graded = np.zeros(chain.n_particles - 1, dtype=int)
graded[spec.graded_index] = 1
target = np.full(chain.n_particles - 1, np.nan)
target[spec.graded_index] = spec.target_f_b_hz()
write_csv(snakemake.output.chain, {
    **chain_table(chain, p.eccentricity),  # the columns of rule chain, then the design's own
    "graded": graded,
    "angle_exact_deg": exact,
    "target_f_b_hz": target,
    "angle_resolution_deg": np.nan if spec.angle_resolution_deg is None else spec.angle_resolution_deg,
    "fitted_to": settings.get("fit", {}).get("fitted_to", ""),  # claim row of data_ref/fig5_claims.csv, if fitted
    "design_source": design_source(settings),
})
write_csv(snakemake.output.band_edges, local_band_edges(chain))
log.info("design %s (%s, graded %s, resolution %s deg, %s): angles %s", name, spec.profile, spec.graded_contacts,
         spec.angle_resolution_deg, f"fitted, {fit}" if fit else "given in config", np.round(chain.angles_deg, 4).tolist())
