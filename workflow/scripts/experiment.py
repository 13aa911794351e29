"""Rules ldv_record and experiment: the synthetic LDV measurement (granular_wsl.experiment) and
the analysis of a folder of recordings (synthetic or real) with the simulation's own functions."""
from pathlib import Path

import numpy as np

from granular_wsl.analysis.spacetime import spacetime_map
from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import WSLCriteria, pick_wsl_from_psd
from granular_wsl.analysis.wsl_table import peaks_to_rows
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv, write_h5, write_psd
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.recordings import read_recordings, write_recordings
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.studies import experiment as ex

log = script_logger(snakemake)

if snakemake.rule == "ldv_record":
    settings = ex.settings_from_config(snakemake.params.ldv)
    sim, attrs = read_simulation(snakemake.input.sim)
    recs = ex.acquire_chain(sim.t, sim.v, settings)
    write_recordings(Path(snakemake.output.manifest).parent, recs,
                     header={"scene": attrs["scene"], "simulation_config_hash": attrs["config_hash"],
                             **provenance(dict(snakemake.params.ldv))})
    log.info("%s: %d recordings, %d samples at %.0f Hz, noise %s, jitter rms %.3g s", attrs["scene"],
             len(recs), recs[0].t_s.size, settings.sampling_rate_hz, settings.noise_mode,
             float(np.std([r.trigger_delay_s for r in recs])))
else:
    sc = snakemake.params.scene
    chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
    recs = read_recordings(snakemake.input.manifest)
    t, v = ex.assemble(recs, chain.n_particles)
    prov = provenance(dict(sc))
    meta = {"scene": sc["scene"], "chain": sc["chain"], "source": sc["source"],
            "recordings": str(snakemake.input.manifest), "beam_angle_deg": recs[0].beam_angle_deg,
            "sampling_rate_hz": recs[0].sampling_rate_hz, **prov}
    write_h5(snakemake.output.data, {"t": t, "v": v, "trigger_delay_s": [r.trigger_delay_s for r in recs]},
             meta, units={"t": "s", "v": "m/s", "trigger_delay_s": "s"})
    p = sc["psd"]
    psd = psd_along_chain(t, v, window=p["window"], nperseg=p["nperseg"], t_start_s=float(p["t_start_s"]),
                          f_max_hz=float(p["f_max_hz"]))
    write_psd(snakemake.output.psd, psd, meta)
    peaks = pick_wsl_from_psd(psd, local_band_edges(chain), WSLCriteria(**sc["wsl"]))
    write_csv(snakemake.output.wsl, peaks_to_rows(sc["scene"], "experiment", peaks))
    st = spacetime_map(t, v, max(1, int(round(float(snakemake.params.block_s) * recs[0].sampling_rate_hz))))
    write_h5(snakemake.output.spacetime, st, meta, units={"t": "s", "abs_v": "m/s", "energy_share": "1"})
    log.info("%s (%s recordings): %s", sc["scene"], sc["source"],
             ", ".join(f"{q.label} {q.freq_hz:.1f} Hz {q.peak_particles}" for q in peaks) or "no WSL peak")
