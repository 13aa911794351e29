"""Rule chain: contact table (angle, beta, delta, k) and local band edges (Eq. 6) of one chain."""
from granular_wsl.physics.chain import build_chain, chain_table, local_band_edges
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
p = snakemake.params
chain = build_chain(snakemake.wildcards.chain, p.angles_deg, Material.from_config(p.material),
                    float(p.precompression_N), Boundary.from_config(p.boundary), p.eccentricity)
write_csv(snakemake.output.chain, chain_table(chain, p.eccentricity))
write_csv(snakemake.output.band_edges, local_band_edges(chain))
log.info("chain %s: %d particles, k from %.4g to %.4g N/m", chain.name, chain.n_particles,
         chain.k.min(), chain.k.max())
