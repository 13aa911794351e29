"""Rule fig1e: beta(alpha) of Eq. (2) over (0, 90] deg with the chain's angles (paper Fig. 1e)."""
from granular_wsl import plotting as pl
from granular_wsl.pipeline.io import read_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance

log = script_logger(snakemake)
law = read_csv(snakemake.input.contact_law)
chain = read_csv(snakemake.input.chain)
fig = pl.fig1e(law["alpha_deg"].to_numpy(), law["beta"].to_numpy(), chain["angle_deg"].to_numpy(),
               chain["beta"].to_numpy())
pl.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(dict(snakemake.params.figures)),
        "Fig. 1e: contact stiffness coefficient beta(alpha)")
log.info("fig1e: %d angles, chain angles %s", len(law), sorted(set(chain["angle_deg"])))
