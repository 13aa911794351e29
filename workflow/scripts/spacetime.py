"""Rule spacetime: |v| on a coarser time grid and per-particle energy share, for space-time maps."""
import numpy as np

from granular_wsl.analysis.spacetime import spacetime_map
from granular_wsl.pipeline.io import read_simulation, write_h5
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
sim, attrs = read_simulation(snakemake.input.sim)
data = spacetime_map(sim.t, sim.v, int(snakemake.params.decimate))
write_h5(snakemake.output.data, data, {"scene": attrs["scene"], "config_hash": attrs["config_hash"],
                                       "package_version": attrs["package_version"],
                                       "f_center_hz": attrs.get("f_center_hz", np.nan)},
         units={"t": "s", "abs_v": "m/s", "energy_share": "1"})
log.info("space-time map %s: %s", attrs["scene"], data["abs_v"].shape)
