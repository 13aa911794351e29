"""Interruption and reproducibility.

(a) A half-written HDF5 is never read as valid: atomic writes (temp file + os.replace), a
    'complete' attribute checked by the readers, and a run killed mid-simulation that is
    then started again completes; temp files of a killed writer are removed by the next one.
(b) Two clean runs of a small scene produce byte-identical tables (CSV) and identical HDF5
    datasets. Files that may differ, and why:
      - results/benchmarks/rules/**.tsv: measured wall-clock times and memory;
      - results/benchmarks/kernels/*.csv: the time of each kernel's first call (rule
        compile_kernels); its kernel column is compared;
      - results/sims/*.h5: the attributes wall_time_s and kernel_cpu_s (integrator wall and CPU
        time), so the bytes
        differ; every dataset and every other attribute is equal;
      - logs/**: timestamps.
    HDF5 files here carry no object timestamps (h5py's default track_times=False), so PSD,
    space-time and synthetic-LDV files come out byte-identical as well; so do the figures
    (granular_wsl.plotting writes no creation date into the PDF, PNG metadata is provenance only).
"""
from __future__ import annotations

import functools
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest
from wfcopy import (
    SNAKEMAKE,
    TINY_TARGETS,
    background,
    result_files,
    scratch,
    snakemake,
    start_early,
    tiny_config,
    workflow_copy,
)

from granular_wsl.integrate import Simulation
from granular_wsl.pipeline.io import (
    atomic_path,
    read_psd,
    read_simulation,
    write_simulation,
)


def _sim(n_t: int = 50, n: int = 5) -> Simulation:
    rng = np.random.default_rng(1)
    return Simulation(t=np.arange(n_t) * 1e-6, u=rng.normal(size=(n_t, n)), v=rng.normal(size=(n_t, n)),
                      u0=rng.normal(size=n_t), f_wall=rng.normal(size=n_t), solver="scipy.DOP853",
                      rtol=1e-8, atol=1e-8, n_steps=10, n_rhs=120, wall_time_s=0.01)


# ------------------------------------------------------------------- (a) unit level
def test_read_simulation_refuses_file_without_complete_attribute(tmp_path):
    good = tmp_path / "good.h5"
    write_simulation(good, _sim(), {"scene": "x"})
    sim, attrs = read_simulation(good)
    assert attrs["complete"] == 1 and np.array_equal(sim.v, _sim().v)

    no_flag = tmp_path / "no_flag.h5"  # every dataset written, the last attribute not
    shutil.copy(good, no_flag)
    with h5py.File(no_flag, "a") as h:
        del h.attrs["complete"]
    with pytest.raises(OSError, match="incomplete"):
        read_simulation(no_flag)


def test_truncated_hdf5_is_refused(tmp_path):
    good = tmp_path / "good.h5"
    write_simulation(good, _sim(2000), {"scene": "x"})
    cut = tmp_path / "cut.h5"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(OSError):
        read_simulation(cut)


def test_stale_temp_files_of_a_killed_writer_are_removed(tmp_path):
    target = tmp_path / "wsl~WSL1_drive~0.9[1].h5"  # Paramspace-like name: glob characters
    stale = tmp_path / f".{target.name}.abc123.part"
    other = tmp_path / ".other.h5.abc123.part"
    stale.write_bytes(b"half")
    other.write_bytes(b"half")
    write_simulation(target, _sim(), {"scene": "x"})
    assert not stale.exists() and other.exists()  # only the temp files of this target
    read_simulation(target)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "sims" / "a.h5"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("killed")
    assert list(target.parent.iterdir()) == []  # neither the target nor a .part file
    write_simulation(target, _sim(), {"scene": "x"})
    before = target.read_bytes()
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("killed")
    assert target.read_bytes() == before and [p.name for p in target.parent.iterdir()] == ["a.h5"]


# ------------------------------------------------------------------ (a) end to end
def _start(wd: Path, *targets: str) -> subprocess.Popen[bytes]:
    """Snakemake in its own process group (so the whole job tree can be signalled)."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    return subprocess.Popen([*SNAKEMAKE, "--cores", "1", *targets], cwd=wd, env=env,
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _kill_mid_simulation(wd: Path, sig: signal.Signals, scene: str = "tiny_chirp") -> None:
    """Start the simulation of ``scene``, wait until its script runs, signal the process group."""
    log, out = wd / "logs" / "simulate" / f"{scene}.log", wd / "results" / "sims" / f"{scene}.h5"
    log.unlink(missing_ok=True)
    proc = _start(wd, str(out.relative_to(wd)))
    try:
        deadline = time.time() + 90
        while not log.exists():
            assert proc.poll() is None, "snakemake ended before the simulation started"
            assert time.time() < deadline, "the simulation did not start"
            time.sleep(0.05)
        # The script opens its log after its imports, right before integrating (~3-6 s here).
        time.sleep(0.5)
        assert not out.exists() and proc.poll() is None, "the simulation ended before the kill"
        os.killpg(proc.pid, sig)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode != 0


@pytest.mark.slow
def test_killed_run_restarts_and_completes(tmp_path):
    cfg = tiny_config()
    sc = cfg["scenes"]["tiny_chirp"]
    sc["duration_s"] = sc["excitation"]["sweep_s"] = 0.06
    sc["solver"]["method"] = "DOP853"  # SciPy path, Python right-hand side: ~5 s, time to kill it
    wd = workflow_copy(tmp_path / "wf", cfg)
    sim = wd / "results" / "sims" / "tiny_chirp.h5"

    # SIGTERM (scheduler pre-emption, Ctrl-C like): Snakemake stops the job, removes its
    # incomplete output and its locks; a plain rerun would simply start again.
    _kill_mid_simulation(wd, signal.SIGTERM)
    assert not sim.exists()
    assert not any((wd / ".snakemake" / "locks").glob("*")), "SIGTERM left a lock"
    # (the next start below runs without --unlock: that is the plain rerun)

    # SIGKILL (node lost, OOM killer): nothing runs on the way out; the lock stays.
    _kill_mid_simulation(wd, signal.SIGKILL)
    assert not sim.exists(), "a killed simulation left a file under its final name"
    psd = "results/psd/tiny_chirp.h5"
    r = snakemake(wd, "--cores", "1", psd)
    assert r.returncode != 0 and "--unlock" in r.stderr, r.stderr[-2000:]
    assert snakemake(wd, "--unlock").returncode == 0
    # The worst case: a half-written file under the final name (as if killed after the rename
    # but before Snakemake recorded the job as done) and a stale temp file.
    sim.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(sim, "w") as h:
        h.create_dataset("t", data=np.zeros(3))  # no 'complete' attribute
    stale = sim.parent / ".tiny_chirp.h5.stale.part"
    stale.write_bytes(b"\x89HDF\r\n\x1a\n truncated")
    with pytest.raises(OSError, match="incomplete"):
        read_simulation(sim)

    r = snakemake(wd, "--cores", "1", psd)
    assert r.returncode != 0 and "--rerun-incomplete" in r.stderr, r.stderr[-2000:]
    assert not (wd / psd).exists()  # nothing downstream ran on the half-written file
    r = snakemake(wd, "--cores", "1", "--rerun-incomplete", psd)
    assert r.returncode == 0, r.stderr[-3000:]

    s, attrs = read_simulation(sim)
    assert attrs["complete"] == 1 and s.t.size == 60001 and np.isfinite(s.v).all()
    p, _ = read_psd(wd / psd)
    assert np.isfinite(p.psd).all()
    assert not stale.exists()  # the rerun's writer removed the killed writer's temp file


# ---------------------------------------------------------------- (b) two clean runs
EXPERIMENT = ["results/experiment/wsl_tiny_chirp.csv"]  # synthetic LDV: seeded noise and jitter
FIGURES = ["results/figures/fig1e.png", "results/figures/fig2.png"]  # + PDFs; paper chain, no simulation
MAY_DIFFER = ("results/benchmarks/", "results/sims/")


@functools.lru_cache(maxsize=1)
def _two_clean_runs() -> list:
    """Two runs side by side (one core each) in fresh copies, started when collection ends."""
    base = scratch("granular-wsl-two-runs-")
    return [background(workflow_copy(base / name), ["--cores", "1", *TINY_TARGETS, *EXPERIMENT, *FIGURES], 600,
                       label=f"clean {name}").start() for name in ("run1", "run2")]


start_early("two_clean_runs", _two_clean_runs)


@pytest.fixture
def two_clean_runs():
    return _two_clean_runs()


@pytest.mark.slow
def test_two_clean_runs_identical(two_clean_runs):
    wds = [run.wd for run in two_clean_runs]
    for run in two_clean_runs:
        p = run.result()
        assert p.returncode == 0, p.stdout[-3000:]
    files = result_files(wds[0])
    assert files == result_files(wds[1])
    tables = [f for f in files if f.endswith(".csv")]
    assert {*TINY_TARGETS, "results/chains/tiny.csv", "results/tables/band_edges_tiny.csv",
            *EXPERIMENT} <= set(tables)
    assert {*FIGURES, *(f.replace(".png", ".pdf") for f in FIGURES)} <= set(files)
    assert not any("sims/chirp" in f for f in files)  # the paper's scenes did not run
    for f in tables:
        if f.startswith("results/benchmarks/kernels/"):  # timings; the kernels compiled must agree
            a, b = (pd.read_csv(wd / f, comment="#")["kernel"].tolist() for wd in wds)
            assert a == b and a, f"{f}: {a} against {b}"
            continue
        assert (wds[0] / f).read_bytes() == (wds[1] / f).read_bytes(), f"{f} differs between runs"
    for f in files:
        a, b = (wds[0] / f).read_bytes(), (wds[1] / f).read_bytes()
        if not f.startswith(MAY_DIFFER):
            assert a == b, f"{f} differs between runs"
    for f in [f for f in files if f.endswith(".h5")]:
        with h5py.File(wds[0] / f) as ha, h5py.File(wds[1] / f) as hb:
            names: list[str] = []
            ha.visit(names.append)
            for n in names:
                if isinstance(ha[n], h5py.Dataset):
                    assert np.array_equal(ha[n][()], hb[n][()], equal_nan=ha[n].dtype.kind == "f"), f"{f}:{n}"
            differ = {k for k in ha.attrs if str(ha.attrs[k]) != str(hb.attrs.get(k))}
            assert differ <= {"wall_time_s", "kernel_cpu_s"}, f"{f}: attributes {differ} differ"


def test_code_fingerprint_follows_the_code(tmp_path):
    from granular_wsl.pipeline.provenance import code_fingerprint

    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    before = code_fingerprint(tmp_path)
    code_fingerprint.cache_clear()
    assert code_fingerprint(tmp_path) == before  # stable
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    code_fingerprint.cache_clear()
    assert code_fingerprint(tmp_path) != before
    assert len(code_fingerprint()) == 16  # the installed package


def test_every_rule_reruns_on_a_code_change():
    # each rule with a script passes its script's code fingerprint (its import closure,
    # pipeline.closure.script_fingerprints) as its first param: Snakemake's params rerun trigger
    import re
    from pathlib import Path

    rules_dir = Path(__file__).resolve().parents[2] / "workflow" / "rules"
    for f in sorted(rules_dir.glob("*.smk")):
        for block in re.split(r"\nrule ", f.read_text())[1:]:
            name = block.split(":", 1)[0]
            script = re.search(r'script:\n        "\.\./scripts/(\w+)\.py"', block)
            assert script, f"{f.name}: rule {name} runs no workflow/scripts/ adapter"
            m = re.search(r'params:\n        code=CODE\["(\w+)"\],', block)
            assert m, f"{f.name}: rule {name} lacks params code=CODE[<script>] as its first param"
            assert m.group(1) == script.group(1), f"{f.name}: rule {name}: CODE[{m.group(1)!r}] is not its script's"


def test_read_h5_refuses_incomplete_files_and_names_missing_datasets(tmp_path):
    import h5py
    import numpy as np
    import pytest

    from granular_wsl.pipeline.io import read_h5, write_h5

    good = tmp_path / "good.h5"
    write_h5(good, {"t": np.arange(3.0)}, {"scene": "x"})
    data, attrs = read_h5(good, ["t"])
    assert data["t"].tolist() == [0.0, 1.0, 2.0] and attrs["scene"] == "x"
    with pytest.raises(KeyError, match="abs_v"):
        read_h5(good, ["t", "abs_v"])
    bad = tmp_path / "bad.h5"
    with h5py.File(bad, "w") as h:  # a file some other writer left half-done
        h["t"] = np.arange(3.0)
    with pytest.raises(OSError, match="incomplete"):
        read_h5(bad, ["t"])


def test_numba_cache_is_dropped_when_the_code_changes(tmp_path):
    # numba checks a cached function against its own module's file only; importing the compiled
    # pieces drops the whole cache of integrate/ when its code changes (no stale inlined code loads)
    from granular_wsl.integrate.compiled import (
        drop_stale_cache as _clear_stale_numba_cache,
    )

    cache = tmp_path / "__pycache__"
    cache.mkdir()
    (cache / "dop853._dop853-1.py311.nbi").write_bytes(b"index")
    (cache / "dop853._dop853-1.py311.1.nbc").write_bytes(b"code")
    (cache / "fast.cpython-311.pyc").write_bytes(b"bytecode")
    _clear_stale_numba_cache(cache, "aaaa")  # no stamp yet: cleared, stamped
    assert sorted(p.name for p in cache.iterdir()) == ["fast.cpython-311.pyc", "numba-code-fingerprint"]
    (cache / "radau._radau-1.py311.nbi").write_bytes(b"index")
    _clear_stale_numba_cache(cache, "aaaa")  # same code: kept
    assert (cache / "radau._radau-1.py311.nbi").exists()
    _clear_stale_numba_cache(cache, "bbbb")  # code changed: dropped
    assert not (cache / "radau._radau-1.py311.nbi").exists()
    assert (cache / "numba-code-fingerprint").read_text().strip() == "bbbb"
