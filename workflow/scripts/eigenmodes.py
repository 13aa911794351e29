"""Rule eigenmodes: eigenfrequencies and mode shapes of the linearised chain (Eq. 5, 6a/6b)."""
import numpy as np

from granular_wsl.physics.chain import chain_from_table
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
p = snakemake.params
tab = read_csv(snakemake.input.chain)
chain = chain_from_table(snakemake.wildcards.chain, tab["angle_deg"], tab["beta"],
                         Material.from_config(p.material).mass, float(p.precompression_N),
                         Boundary.from_config(p.boundary))
modes = eigenmodes(chain)
n = chain.n_particles
write_csv(snakemake.output.table, {
    "mode": np.repeat(np.arange(1, n + 1), n),
    "freq_hz": np.repeat(modes.freq_hz, n),
    "freq_uncertainty_hz": np.repeat(modes.freq_uncertainty_hz, n),
    "participation_number": np.repeat(modes.participation_number, n),
    "particle": np.tile(np.arange(1, n + 1), n),
    "amplitude": modes.shapes.T.ravel(),
})
log.info("%d modes from %.1f to %.1f Hz", n, modes.freq_hz[0], modes.freq_hz[-1])
