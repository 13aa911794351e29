"""Rule psd: PSD of the velocity at every particle (scipy.signal), frequency in Hz."""
from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.pipeline.io import read_simulation, write_psd
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
p = snakemake.params.psd
sim, attrs = read_simulation(snakemake.input.sim)
psd = psd_along_chain(sim.t, sim.v, window=p["window"], nperseg=p["nperseg"],
                      t_start_s=float(p["t_start_s"]), f_max_hz=float(p["f_max_hz"]))
write_psd(snakemake.output.psd, psd, {"scene": attrs["scene"], "chain": attrs["chain"],
                                      "config_hash": attrs["config_hash"],
                                      "solver": attrs["solver"], "rtol": attrs["rtol"],
                                      "package_version": attrs["package_version"]})
log.info("PSD %s: %d bins, resolution %.3f Hz", attrs["scene"], psd.freq_hz.size, psd.resolution_hz)
