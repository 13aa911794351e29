"""Rule chain: contact table (angle, beta, delta, k), local band edges (Eq. 6) and eigenmodes
(Eq. 5, 6a/6b) of one chain, at the chain's material, F0 and boundary."""
from granular_wsl.physics.chain import build_chain, chain_from_table, chain_table, local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.tables import eigenmodes_table

log = script_logger(snakemake)
p, out = snakemake.params, snakemake.output
mat, bnd = Material.from_config(p.material), Boundary.from_config(p.boundary)
chain = build_chain(snakemake.wildcards.chain, p.angles_deg, mat, float(p.precompression_N), bnd, p.eccentricity)
write_csv(out.chain, chain_table(chain, p.eccentricity))
write_csv(out.band_edges, local_band_edges(chain))
tab = read_csv(out.chain)  # the eigenmodes of the chain as its table records it (beta to 12 digits)
modes = eigenmodes(chain_from_table(chain.name, tab["angle_deg"], tab["beta"], mat.mass, chain.precompression_N, bnd))
write_csv(out.eigenmodes, eigenmodes_table(modes))
log.info("chain %s: %d particles, k from %.4g to %.4g N/m; modes from %.1f to %.1f Hz", chain.name,
         chain.n_particles, chain.k.min(), chain.k.max(), modes.freq_hz[0], modes.freq_hz[-1])
