"""Rule fig5: tailored Bloch oscillations (granular_wsl.plotting.fig5): PSD maps of the designs
under the chirp with the band edges, |v| space-time maps under the GMSP at f_c with each pulse
scene's BO row (results/bloch/<scene>.csv)."""
from pathlib import Path

import pandas as pd

from granular_wsl import plotting
from granular_wsl.pipeline.io import read_csv, read_psd, read_simulation
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance

log = script_logger(snakemake)
p, inp = snakemake.params, snakemake.input
bloch = pd.concat([read_csv(f) for f in inp.bloch], ignore_index=True).set_index("scene")
inputs = plotting.Fig5Inputs([read_csv(f) for f in inp.chains], [Path(f).stem for f in inp.chains],
                             [read_csv(f) for f in inp.band_edges], [read_psd(f)[0] for f in inp.psd],
                             [read_simulation(f)[0] for f in inp.sims], bloch, list(p.pulse_scenes))
out = snakemake.output
for raw, paths in ((False, [out.png, out.pdf]), (True, [out.png_raw, out.pdf_raw])):
    fig = plotting.fig5(inputs, tuple(p.f_range_hz), float(p.psd_decades), p.t_max_s, raw=raw)
    plotting.save(fig, paths, provenance(p.provenance),
                  "Fig. 5: tailored Bloch oscillations" + (" (raw |v|)" if raw else ""))
log.info("fig5: %s / %s", p.psd_scenes, p.pulse_scenes)
