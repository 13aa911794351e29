"""Rules ldv_record and experiment: the synthetic LDV measurement and the analysis of a folder of
recordings (synthetic or real) with the simulation's own functions (studies.experiment)."""
from pathlib import Path

from granular_wsl.analysis.wsl_table import peaks_to_rows
from granular_wsl.pipeline.io import read_csv, read_simulation, write_csv, write_h5, write_psd
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.recordings import read_recordings, recordings_digest, recordings_provenance, write_recordings
from granular_wsl.pipeline.scene import chain_for_scene
from granular_wsl.studies import experiment as ex

log = script_logger(snakemake)
if snakemake.rule == "ldv_record":
    sim, attrs = read_simulation(snakemake.input.sim)
    recs = ex.acquire_chain(sim.t, sim.v, ex.settings_from_config(snakemake.params.ldv))
    write_recordings(Path(snakemake.output.manifest).parent, recs, header={
        "scene": attrs["scene"], "simulation_config_hash": attrs["config_hash"], **provenance(dict(snakemake.params.ldv))})
    log.info("%s: %d recordings of %d samples", attrs["scene"], len(recs), recs[0].t_s.size)
else:
    sc = snakemake.params.scene
    recs = read_recordings(snakemake.input.manifest)
    a = ex.analyse_recordings(recs, chain_for_scene(sc, read_csv(snakemake.input.chain)), sc["psd"], sc["wsl"],
                              snakemake.params.block_s)
    files = recordings_provenance(snakemake.input.manifest)  # {file: sha256} of what was read
    meta = {"scene": sc["scene"], "chain": sc["chain"], "source": sc["source"], "recordings": sc["recordings"],
            "recordings_sha256": files, "recordings_digest": recordings_digest(files), **provenance(dict(sc))}
    write_h5(snakemake.output.data, {"t": a.t, "v": a.v, "trigger_delay_s": a.trigger_delay_s},
             {**meta, "beam_angle_deg": recs[0].beam_angle_deg, "sampling_rate_hz": recs[0].sampling_rate_hz},
             units={"t": "s", "v": "m/s", "trigger_delay_s": "s"})
    write_psd(snakemake.output.psd, a.psd, meta)
    write_csv(snakemake.output.wsl, peaks_to_rows(sc["scene"], "experiment", a.peaks).assign(
        recordings=sc["recordings"], recordings_digest=meta["recordings_digest"]))
    write_h5(snakemake.output.spacetime, a.spacetime, meta, units={"t": "s", "abs_v": "m/s", "energy_share": "1"})
    log.info("%s (%s): %s", sc["scene"], sc["source"], ", ".join(f"{q.label} {q.freq_hz:.1f} Hz" for q in a.peaks) or "no WSL")
