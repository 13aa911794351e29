"""Rule eigenmodes: eigenfrequencies and mode shapes of the linearised chain (Eq. 5, 6a/6b)."""
import numpy as np

from granular_wsl.io import read_csv, write_csv
from granular_wsl.linear import eigenmodes
from granular_wsl.logs import script_logger
from granular_wsl.params import Boundary, Material
from granular_wsl.chain import chain_from_table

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
