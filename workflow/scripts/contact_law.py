"""Rule contact_law: beta(alpha) of Eq. (2) and k at F0 over (0, 90] deg, both eccentricity models."""
import numpy as np

from granular_wsl.physics.contact import contact_law_table
from granular_wsl.physics.params import Material
from granular_wsl.pipeline.io import write_csv
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
p = snakemake.params
n = int(p.n_angles)
alphas = np.linspace(90.0 / n, 90.0, n)  # evenly spaced in (0, 90], ends at exactly 90
table = contact_law_table(alphas, Material.from_config(p.material), float(p.precompression_N), p.eccentricity)
write_csv(snakemake.output.table, table)
log.info("beta(90 deg) = %.9g N/m^1.5, beta(%.3g deg) = %.9g; model %s",
         table["beta"][-1], alphas[0], table["beta"][0], p.eccentricity)
