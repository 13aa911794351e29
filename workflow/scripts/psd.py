"""Rule psd: PSD of the velocity at every particle (scipy.signal), frequency in Hz, and the WSL
peaks of that PSD map (band edges of the scene's chain, Eq. 6)."""
from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import WSLCriteria, pick_wsl_from_psd
from granular_wsl.analysis.wsl_table import peaks_to_rows
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv, write_psd
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import chain_for_scene

log = script_logger(snakemake)
sc = snakemake.params.scene
p = sc["psd"]
sim, attrs = read_simulation(snakemake.input.sim)
psd = psd_along_chain(sim.t, sim.v, window=p["window"], nperseg=p["nperseg"],
                      t_start_s=float(p["t_start_s"]), f_max_hz=float(p["f_max_hz"]))
write_psd(snakemake.output.psd, psd, {"scene": attrs["scene"], "chain": attrs["chain"],
                                      "config_hash": attrs["config_hash"],
                                      "solver": attrs["solver"], "rtol": attrs["rtol"],
                                      "package_version": attrs["package_version"]})
peaks = pick_wsl_from_psd(psd, local_band_edges(chain_for_scene(sc, read_csv(snakemake.input.chain))),
                          WSLCriteria(**sc["wsl"]))
rows = peaks_to_rows(sc["scene"], "psd", peaks)
rows["solver"], rows["rtol"] = attrs["solver"], attrs["rtol"]
write_csv(snakemake.output.wsl, rows)
log.info("PSD %s: %d bins, resolution %.3f Hz; %s", attrs["scene"], psd.freq_hz.size, psd.resolution_hz,
         ", ".join(f"{q.label} {q.freq_hz:.1f} Hz {q.peak_particles}" for q in peaks) or "no WSL peak")
