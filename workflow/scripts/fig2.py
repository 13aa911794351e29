"""Rule fig2: (a) Bloch dispersion of the uniform dimer, (b) local band edges (Eq. 6) along the
graded chain (paper Fig. 2)."""
import numpy as np

from granular_wsl import plotting as pl
from granular_wsl.physics.chain import dimer_band_edges
from granular_wsl.physics.linear import dimer_dispersion
from granular_wsl.physics.params import Material
from granular_wsl.pipeline.io import read_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance

log = script_logger(snakemake)
dimer = read_csv(snakemake.input.dimer)
mass = Material.from_config(snakemake.params.material).mass
k_s, k_h = float(dimer["k_N_per_m"].min()), float(dimer["k_N_per_m"].max())
edges_hz = tuple(float(w) / (2 * np.pi) for w in dimer_band_edges(k_s, k_h, mass))
edges = {c: v.to_numpy() for c, v in read_csv(snakemake.input.band_edges).items()}
fig = pl.fig2(dimer_dispersion(k_s, k_h, mass), edges_hz, k_s, k_h, edges)
pl.save(fig, [snakemake.output.png, snakemake.output.pdf],
        provenance({"figures": dict(snakemake.params.figures), "material": dict(snakemake.params.material)}),
        "Fig. 2: dimer dispersion and local band edges")
log.info("fig2: dimer k_s %.4g, k_h %.4g N/m; f_a, f_b, f_c = %s Hz", k_s, k_h, [round(f, 1) for f in edges_hz])
