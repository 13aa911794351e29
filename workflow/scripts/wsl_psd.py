"""Rule wsl_psd: WSL peaks of a scene's PSD map."""
from granular_wsl.analysis.wsl import WSLCriteria, pick_wsl_from_psd
from granular_wsl.analysis.wsl_table import peaks_to_rows
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.pipeline.io import read_csv, read_psd, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import chain_for_scene

log = script_logger(snakemake)
sc = snakemake.params.scene
chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
psd, attrs = read_psd(snakemake.input.psd)
peaks = pick_wsl_from_psd(psd, local_band_edges(chain), WSLCriteria(**sc["wsl"]))
rows = peaks_to_rows(sc["scene"], "psd", peaks)
rows["solver"], rows["rtol"] = attrs["solver"], attrs["rtol"]
write_csv(snakemake.output.table, rows)
log.info("%s: %s", sc["scene"], ", ".join(f"{p.label} {p.freq_hz:.1f} Hz {p.peak_particles}" for p in peaks) or "no WSL peak")
