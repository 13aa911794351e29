"""Rule noise_sweep: the synthetic experiment at decreasing SNR, where WSL peak picking fails."""

from granular_wsl import plotting as pl
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.studies import experiment as ex
from granular_wsl.studies.experiment import NoiseSweepSettings

log = script_logger(snakemake)
sc, sw = snakemake.params.scene, snakemake.params.sweep
sim, attrs = read_simulation(snakemake.input.sim)
chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
p = sc["psd"]
sweep = ex.noise_sweep(sim.t, sim.v, ex.settings_from_config(snakemake.params.ldv), NoiseSweepSettings.from_config(sw),
                       ex.peaks_from_table(read_csv(snakemake.input.sim_wsl)), local_band_edges(chain),
                       WSLCriteria(**sc["wsl"]),
                       {"window": p["window"], "nperseg": p["nperseg"], "t_start_s": float(p["t_start_s"]),
                        "f_max_hz": float(p["f_max_hz"])})
sweep.insert(0, "scene", sc["scene"])
write_csv(snakemake.output.table, sweep)
summary = ex.sweep_summary(sweep)
summary.insert(0, "scene", sc["scene"])
write_csv(snakemake.output.summary, summary)
prov = provenance({"ldv": dict(snakemake.params.ldv), "sweep": dict(sw), "sim": attrs["config_hash"]})
pl.save(pl.noise_sweep_figure(summary, sweep), [snakemake.output.png, snakemake.output.pdf], prov,
        f"Noise sweep of the synthetic LDV experiment, scene {sc['scene']}")
log.info("\n%s", summary.to_string())
