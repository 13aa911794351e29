"""End-to-end: a small user-defined chain and scenes through snakemake in a temporary directory."""
from __future__ import annotations

import functools
import shutil
import subprocess
from pathlib import Path

import h5py
import pandas as pd
import pytest
import yaml
from wfcopy import ROOT, Background, background, scratch, snakemake, start_early

# The shipped config plus two small scenes on a user-defined chain; the paper's scenes stay
# defined (other sections refer to them) but produce nothing, so only the small ones run.
with open(ROOT / "config.yaml") as _f:
    SMALL = yaml.safe_load(_f)
SMALL["chains"]["short"] = {"angles_deg": [90, 5, 90, 15, 90, 40, 90, 40]}
for _sc in SMALL["scenes"].values():
    _sc["products"] = []
    _sc.get("model", {}).pop("contact", None)
# the figures and the noise sweep name paper scenes, which now produce nothing: left out
SMALL["figures"].update({"psd_scene": None, "spacetime": []})
SMALL["experiment"]["noise_sweep"]["scene"] = None
SMALL["scenes"].update({
        "sweep": {"chain": "short", "duration_s": 0.012, "products": ["psd", "wsl_peaks"],
                  "excitation": {"kind": "chirp", "sweep_s": 0.006, "amplitude": {"max_force_N": 0.5}}},
        "pulse": {"chain": "short", "duration_s": 0.0035, "products": ["spacetime"],
                  "excitation": {"kind": "gmsp", "f_center_hz": "WSL1", "amplitude": {"displacement_m": 4e-9}}},
})


def _workdir(tmp: Path, cfg: dict) -> Path:
    for item in ("Snakefile", "workflow", "data_ref"):
        src = ROOT / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp / item)
    (tmp / "config.yaml").write_text(yaml.safe_dump(cfg))
    return tmp


def _run(wd: Path, *args: str) -> subprocess.CompletedProcess:
    return snakemake(wd, "--cores", "2", *args, timeout=600)


@functools.lru_cache(maxsize=1)
def _small_run() -> Background:
    """The small scenes' run, started when collection ends (tests/conftest.py)."""
    wd = _workdir(scratch("granular-wsl-e2e-"), SMALL)
    return background(wd, ["--cores", "2", "results/tables/wsl_peaks.csv", "results/spacetime/pulse.h5",
                           "results/tables/contact_law.csv"], 600, label="test_pipeline small scenes").start()


start_early("small_run", _small_run)


@pytest.fixture(scope="module")
def small_run():
    res = _small_run().result()
    assert res.returncode == 0, res.stdout[-3000:]
    return _small_run().wd


@pytest.mark.slow
def test_small_chain_end_to_end(small_run):
    t = pd.read_csv(small_run / "results/tables/wsl_peaks.csv", comment="#")
    for col in ("scene", "label", "source", "freq_hz", "freq_uncertainty_hz", "peak_particles",
                "paper_freq_hz", "rel_error"):
        assert col in t.columns
    psd = t[t.source == "psd"].set_index("label")
    eig = t[t.source == "eigen"].set_index("label")
    assert len(psd) >= 1 and set(psd.index) <= set(eig.index)
    for label in psd.index:  # PSD peak vs eigenvalue, within the stated uncertainty + resolution
        assert abs(psd.freq_hz[label] - eig.freq_hz[label]) <= 2 * psd.freq_uncertainty_hz[label]
        # the solver's share comes from the work-precision report and is far below a PSD bin
        assert 0 <= psd.solver_error_hz[label] < 0.01 * psd.resolution_uncertainty_hz[label]
        assert psd.freq_uncertainty_hz[label] == pytest.approx(
            psd.resolution_uncertainty_hz[label] + psd.solver_error_hz[label], rel=1e-9)
    with h5py.File(small_run / "results/sims/sweep.h5") as h:
        assert h["v"].shape == (12001, 9) and h["t"].attrs["units"] == "s"
        for a in ("solver", "rtol", "atol", "n_steps", "wall_time_s", "package_version", "config_hash"):
            assert a in h.attrs
    chain = pd.read_csv(small_run / "results/chains/short.csv", comment="#")
    assert list(chain.columns[:1]) == ["contact"] and len(chain) == 8


@pytest.mark.slow
def test_targets_compute_only_what_they_need(small_run):
    # the contact law needs no simulation; a pulse scene needs no chirp
    (small_run / "results/tables/contact_law.csv").unlink()
    dry = _run(small_run, "-n", "results/tables/contact_law.csv")
    assert dry.returncode == 0, dry.stderr
    assert "simulate" not in dry.stdout and "contact_law" in dry.stdout
    shutil.rmtree(small_run / "results/sims")
    dry = _run(small_run, "-n", "--forceall", "results/spacetime/pulse.h5")
    assert dry.returncode == 0, dry.stderr
    assert "results/sims/pulse.h5" in dry.stdout and "results/sims/sweep.h5" not in dry.stdout


@pytest.mark.slow
def test_bad_config_stops_before_any_job(tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(SMALL))
    cfg["chains"]["short"]["angles_deg"][2] = 0.0
    wd = _workdir(tmp_path, cfg)
    res = _run(wd)
    assert res.returncode != 0
    assert "chains.short.angles_deg[2]" in res.stderr + res.stdout
    assert not (wd / "results").exists()


@pytest.mark.slow
def test_standalone_user_config_plans(tmp_path):
    # a config with none of the paper's chains or scenes: every stage that needs them stays out
    cfg = {k: SMALL[k] for k in ("material", "precompression_N", "boundary")}
    cfg["chains"] = {"mine": {"angles_deg": [90, 10, 90, 20, 90, 30, 90, 40]}}
    cfg["scenes"] = {"mine_chirp": SMALL["scenes"]["sweep"] | {"chain": "mine"}}
    wd = _workdir(tmp_path, cfg)
    dry = _run(wd, "-n")
    assert dry.returncode == 0, dry.stderr[-2000:]
    assert "results/tables/wsl_peaks.csv" in dry.stdout and "fig3" not in dry.stdout
