"""Rule wsl_eigen: a scene's eigenmodes (Eq. 5, 6a/6b) and the WSL states among them, at the
scene's material, F0 and boundary."""
from granular_wsl.analysis.wsl import WSLCriteria, pick_wsl_from_modes
from granular_wsl.analysis.wsl_table import peaks_to_rows
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.pipeline.tables import eigenmodes_table

log = script_logger(snakemake)
sc = snakemake.params.scene
chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
modes = eigenmodes(chain)
peaks = pick_wsl_from_modes(modes, local_band_edges(chain), WSLCriteria(**sc["wsl"]))
write_csv(snakemake.output.table, peaks_to_rows(sc["scene"], "eigen", peaks))
write_csv(snakemake.output.eigenmodes, eigenmodes_table(modes))
log.info("%s: %s", sc["scene"], ", ".join(f"{p.label} {p.freq_hz:.1f} Hz {p.peak_particles}" for p in peaks))
