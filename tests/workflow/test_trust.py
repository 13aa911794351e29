"""The workflow under bad data and careless use, through the Snakemake CLI in a private copy:
edited recordings rerun, names and recordings keys refused before any job, overlays reported,
`--report` on a partial run lists everything missing at once."""
from __future__ import annotations

import hashlib

import h5py
import numpy as np
import pandas as pd
import pytest
import yaml
from wfcopy import TINY_TARGETS, result_files, snakemake, tiny_config, workflow_copy

from granular_wsl.pipeline import recordings as rec_io
from granular_wsl.pipeline.config import main
from granular_wsl.studies import experiment as ex

pytestmark = pytest.mark.slow


def _lab_folder(root, with_sha=False):
    """Five particles at 100 kHz, 0.02 s, a 12 kHz ring-down on particles 3-4, manifest as a lab
    would write it (without sha256 unless asked)."""
    t = np.arange(2000) / 1e5
    ring = np.exp(-t / 0.01) * np.sin(2 * np.pi * 1.2e4 * t)
    v = ring[:, None] * np.array([0.02, 0.2, 1.0, 0.8, 0.05]) * 1e-3
    rec_io.write_recordings(root, ex.acquire_chain(t, v, ex.LDVSettings(sampling_rate_hz=1e5, noise_mode="none")))
    if not with_sha:
        man = pd.read_csv(root / "manifest.csv").drop(columns="sha256", errors="ignore").assign(source="real")
        man.to_csv(root / "manifest.csv", index=False)
    return root


def _experiment_config(folder):
    cfg = tiny_config()
    cfg["scenes"]["tiny_chirp"]["products"].append("experiment")
    cfg["experiment"] = {"recordings": {"tiny_chirp": str(folder)}}
    return cfg


def test_edited_recording_reruns_and_outputs_name_their_files(tmp_path):
    folder = _lab_folder(tmp_path / "lab")
    wd = workflow_copy(tmp_path / "wf", _experiment_config(folder))
    target = "results/experiment/wsl_tiny_chirp.csv"
    res = snakemake(wd, "--cores", "1", target)
    assert res.returncode == 0, res.stderr[-3000:]
    with h5py.File(wd / "results/experiment/tiny_chirp.h5") as h:
        files = yaml.safe_load(h.attrs.get("recordings_sha256", "{}"))
    sha3 = hashlib.sha256((folder / "particle_03.csv").read_bytes()).hexdigest()
    table = pd.read_csv(wd / target, comment="#")
    assert "Nothing to be done" in snakemake(wd, "-n", target).stdout
    # every v_beam of one particle set to 0: the experiment job is out of date
    p = folder / "particle_03.csv"
    p.write_text("\n".join(line.split(",")[0] + ",0.0" if line[:1].isdigit() else line
                           for line in p.read_text().splitlines()) + "\n")
    dry = snakemake(wd, "-n", target)
    assert dry.returncode == 0 and "rule experiment:" in dry.stdout, dry.stdout[-3000:]
    # the outputs name the files they came from, with their hashes
    assert sorted(files) == ["manifest.csv"] + [f"particle_{p:02d}.csv" for p in range(1, 6)]
    assert files["particle_03.csv"] == sha3
    assert set(table["recordings_digest"]) == {rec_io.recordings_digest(files)}


def test_edited_recording_with_checksums_is_refused(tmp_path):
    folder = _lab_folder(tmp_path / "lab", with_sha=True)
    p = folder / "particle_02.csv"
    p.write_text(p.read_text().replace("e-0", "e-1", 5))
    wd = workflow_copy(tmp_path / "wf", _experiment_config(folder))
    res = snakemake(wd, "--cores", "1", "results/experiment/wsl_tiny_chirp.csv")
    assert res.returncode != 0
    assert "particle_02.csv: sha256" in res.stderr and "Fix:" in res.stderr, res.stderr[-3000:]
    assert not [f for f in result_files(wd) if f.startswith("results/experiment")]


@pytest.mark.parametrize("name", ["x(1", "a/b"])
def test_unsafe_chain_name_refused_before_any_job(tmp_path, name):
    cfg = tiny_config()
    cfg["chains"][name] = cfg["chains"].pop("tiny")
    for sc in ("tiny_chirp", "tiny_pulse"):
        cfg["scenes"][sc]["chain"] = name
    wd = workflow_copy(tmp_path / "wf", cfg)
    res = snakemake(wd, "-n", *TINY_TARGETS)
    assert res.returncode != 0
    assert f"chains.{name}: the name {name!r} may contain only letters" in res.stderr, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and not (wd / "logs").exists()


def test_recordings_key_typo_refused_before_any_job(tmp_path):
    folder = _lab_folder(tmp_path / "lab")
    cfg = _experiment_config(folder)
    cfg["experiment"]["recordings"] = {"tiny_chrip": str(folder)}
    wd = workflow_copy(tmp_path / "wf", cfg)
    res = snakemake(wd, "-n", "results/experiment/wsl_tiny_chirp.csv")
    assert res.returncode != 0 and "experiment.recordings.tiny_chrip: unknown scene" in res.stderr, res.stderr[-3000:]


def test_overlays_reported_and_hybrid_refused(tmp_path, monkeypatch, capsys):
    wd = workflow_copy(tmp_path / "wf")
    (wd / "a.yaml").write_text("scenes:\n  tiny_chirp:\n    duration_s: 0.004\n")
    (wd / "b.yaml").write_text("scenes:\n  tiny_pulse:\n    excitation:\n      kind: chirp\n      sweep_s: 0.002\n")
    res = snakemake(wd, "-n", *TINY_TARGETS, "--configfile", "a.yaml")
    assert res.returncode == 0, res.stderr[-3000:]
    assert "a.yaml redefines scene 'tiny_chirp' of config.yaml: scenes.tiny_chirp.duration_s" in res.stderr
    res = snakemake(wd, "-n", *TINY_TARGETS, "--configfile", "a.yaml", "b.yaml")
    assert res.returncode != 0
    assert "scenes.tiny_pulse.excitation.kind = 'chirp' redefines scene 'tiny_pulse'" in res.stderr, res.stderr[-3000:]
    assert "Traceback" not in res.stderr and not (wd / "logs").exists()
    # the config command line, given the same overlays, refuses with the same message
    monkeypatch.chdir(wd)
    capsys.readouterr()
    assert main(["a.yaml", "b.yaml"]) == 1
    refusal = capsys.readouterr().err.splitlines()[-1]
    assert "redefines scene 'tiny_pulse'" in refusal and refusal in res.stderr.splitlines(), refusal


def test_report_on_partial_run_lists_every_missing_file(tmp_path):
    wd = workflow_copy(tmp_path / "wf")
    res = snakemake(wd, "--report", "report.html")
    assert res.returncode != 0 and not (wd / "report.html").exists()
    err = res.stderr
    assert "the report needs the outputs of a complete run" in err, err[-3000:]
    listed = [line for line in err.splitlines() if line.startswith("  - results/")]
    assert len(listed) > 10 and "  - results/tables/contact_law.csv" in listed
    assert "snakemake --cores 2" in err
