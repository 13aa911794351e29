"""Rule fig4: |v| space-time maps of the pulse scenes at WSL1 and WSL2, simulation (a, c) and
synthetic experiment (b, d), localisation region from the chirp scene's WSL table (paper Fig. 4)."""
from granular_wsl import plotting as pl
from granular_wsl.pipeline.io import read_csv, read_h5
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance

log = script_logger(snakemake)
fc = snakemake.params.figures
table = read_csv(snakemake.input.wsl)
table = table[(table["scene"] == snakemake.params.psd_scene) & (table["source"] == "psd")].set_index("label")


def load(path):
    data, attrs = read_h5(path, ["t", "abs_v"])
    return data["t"], data["abs_v"], str(attrs.get("config_hash", "")), str(attrs.get("source", ""))


rows, hashes, sources = [], [], set()
for spec, sim_path, exp_path in zip(fc["spacetime"], snakemake.input.sim, snakemake.input.exp):
    ts, vs, hs, _ = load(sim_path)
    te, ve, he, src = load(exp_path)
    hashes += [hs, he]
    sources.add(src)
    region = None
    if spec["label"] in table.index:
        parts = [int(x) for x in str(table.loc[spec["label"], "peak_particles"]).split(";")]
        region = (min(parts), max(parts))
    else:
        log.warning("%s not in the WSL table of %s: no localisation region drawn", spec["label"], snakemake.params.psd_scene)
    rows.append((f"{spec['scene']} ({spec['label']})", ts, vs, te, ve, region))
fig = pl.fig4(rows, fc["t_max_s"], exp_title="LDV (real)" if sources == {"real"} else "synthetic LDV",
              envelope_s=float(fc["envelope_s"]))
pl.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance({"figures": dict(fc), "inputs": hashes}),
        "Fig. 4: space-time maps of |v| under GMSP excitation at WSL1 and WSL2")
log.info("fig4: %s", [(r[0], r[5]) for r in rows])
