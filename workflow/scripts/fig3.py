"""Rule fig3: PSD maps of the chirp scene, simulation (a) and synthetic experiment (b), and the
mode shapes |amplitude| at WSL1, WSL2 (c, d) (paper Fig. 3)."""
from granular_wsl import plotting as pl
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.pipeline.io import read_csv, read_psd
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.studies import experiment as ex

log = script_logger(snakemake)
fc = snakemake.params.figures
sc = fc["scene"]
psd_sim, a_sim = read_psd(snakemake.input.psd_sim)
psd_exp, a_exp = read_psd(snakemake.input.psd_exp)
table = read_csv(snakemake.input.wsl_sim)
sim_peaks = ex.peaks_from_table(table[(table["scene"] == sc["scene"]) & (table["source"] == "psd")])
exp_peaks = ex.peaks_from_table(read_csv(snakemake.input.wsl_exp))
edges = local_band_edges(chain_for_scene(sc, read_csv(snakemake.input.chain)))
pairs = dict((s.label, (s, e)) for s, e in ex.match_peaks(sim_peaks, exp_peaks, float(fc["match_rel_distance"])))
shapes = []
for label in fc["mode_shape_labels"]:
    if label not in pairs:
        raise ValueError(f"figures.mode_shape_labels: {label} not found in the simulation of {sc['scene']} "
                         f"(found {sorted(pairs)}); list WSLs the scene has")
    s, e = pairs[label]
    title = f"{label}: sim {s.freq_hz / 1e3:.2f} kHz" + (f", exp {e.freq_hz / 1e3:.2f} kHz" if e else ", exp: not found")
    shapes.append((title, ex.psd_mode_shape(psd_sim, s.freq_hz),
                   ex.psd_mode_shape(psd_exp, e.freq_hz) if e else None, s.peak_particles))
fig = pl.fig3(pl.PSDPanel(psd_sim.freq_hz, psd_sim.psd, [(p.label, p.freq_hz, p.centre_particle) for p in sim_peaks]),
              pl.PSDPanel(psd_exp.freq_hz, psd_exp.psd, [(p.label, p.freq_hz, p.centre_particle) for p in exp_peaks]),
              edges, shapes, tuple(fc["f_range_hz"]), float(fc["psd_decades"]),
              exp_title="LDV experiment (real recordings)" if a_exp.get("source") == "real" else "synthetic LDV experiment")
pl.save(fig, [snakemake.output.png, snakemake.output.pdf],
        provenance({"figures": dict(fc), "sim": a_sim.get("config_hash"), "exp": a_exp.get("config_hash")}),
        f"Fig. 3: PSD along the chain, scene {sc['scene']}, simulation and {a_exp.get('source')} experiment")
log.info("fig3: sim %s; exp %s", [(p.label, round(p.freq_hz, 1)) for p in sim_peaks],
         [(p.label, round(p.freq_hz, 1)) for p in exp_peaks])
