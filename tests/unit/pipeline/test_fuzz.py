"""Fuzz: seeded random perturbations of a valid configuration and of a valid recordings folder.

Each case ends either in a clean result (the configuration validates, every scene resolves and
every chain builds; the recordings read and go through rule experiment's analysis: assemble,
PSD, WSL peaks, space-time map) or in a clear refusal (ConfigError /
RecordingError naming the place and the fix); never another exception. The readers write
nothing, so a refusal leaves no output. Bounded: N_CONFIG + N_RECORDINGS cases, stops early at
TIME_BUDGET_S.
"""
from __future__ import annotations

import copy
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from wfcopy import SCHEMA, tiny_config

from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline import recordings as rec_io
from granular_wsl.pipeline.config import ConfigError, resolve_scene, validate_config
from granular_wsl.studies import experiment as ex

SEED = 20261215
N_CONFIG = 300
N_RECORDINGS = 300
TIME_BUDGET_S = 25.0  # per test; each stays well under the suite's 60 s bound

TOKENS: list[Any] = [None, 0, 0.0, -1.0, 1.0, 1e30, -1e-30, float("nan"), float("inf"), "abc", "72e9", "",
                     "WSL7", "WSL1", [], [1.0], {}, {"x": 1}, True, "x(1", "a/b", 3, 2.5]


def _leaves(node: Any, path: tuple = ()) -> list[tuple]:
    if isinstance(node, dict):
        out = [path] if path else []
        for k, v in node.items():
            out += _leaves(v, path + (k,))
        return out
    if isinstance(node, list):
        return [path] + [p for i, v in enumerate(node) for p in _leaves(v, path + (i,))]
    return [path]


def _perturb(cfg: dict, rng: np.random.Generator) -> str:
    paths = _leaves(cfg)
    path = paths[int(rng.integers(len(paths)))]
    parent = cfg
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    old = parent[key]
    op = int(rng.integers(5))
    if op == 0 and isinstance(parent, dict):
        del parent[key]
        return f"delete {path}"
    if op == 1 and isinstance(parent, dict):
        parent[str(key) + "x"] = parent.pop(key)
        return f"rename {path}"
    if op == 2 and isinstance(old, (int, float)) and not isinstance(old, bool):
        parent[key] = old * float(rng.choice([-1.0, 0.0, 1e-6, 1e6, 1.5]))
        return f"scale {path}"
    parent[key] = copy.deepcopy(TOKENS[int(rng.integers(len(TOKENS)))])
    return f"set {path} = {parent[key]!r}"


def _clean_config_result(cfg: dict) -> None:
    """What the first jobs do with a valid configuration: resolve scenes, build chains."""
    for name in cfg["scenes"]:
        resolve_scene(cfg, name)
    mat = Material.from_config(cfg["material"])
    for name, ch in cfg["chains"].items():
        chain = build_chain(name, ch["angles_deg"], mat, float(cfg["precompression_N"]),
                            Boundary.from_config(cfg["boundary"]), cfg["contact_law"]["eccentricity"])
        assert np.all(np.isfinite(chain.k)), name


def test_fuzz_config() -> None:
    rng = np.random.default_rng(SEED)
    base = tiny_config()
    start = time.perf_counter()
    counts = {"valid": 0, "refused": 0}
    for case in range(N_CONFIG):
        if time.perf_counter() - start > TIME_BUDGET_S:
            break
        cfg = copy.deepcopy(base)
        what = [_perturb(cfg, rng) for _ in range(int(rng.integers(1, 4)))]
        try:
            validate_config(cfg, SCHEMA)
        except ConfigError as err:
            msg = str(err)
            assert msg.startswith("invalid configuration") and "Traceback" not in msg, (case, what, msg)
            counts["refused"] += 1
            continue
        except Exception as err:  # noqa: BLE001 - the point of the test
            pytest.fail(f"case {case} {what}: {type(err).__name__}: {err}")
        try:
            _clean_config_result(cfg)
        except Exception as err:  # noqa: BLE001
            pytest.fail(f"case {case} {what}: validated, then {type(err).__name__}: {err}")
        counts["valid"] += 1
    n = counts["valid"] + counts["refused"]
    print(f"config fuzz: {n} cases ({counts}) in {time.perf_counter() - start:.1f} s")
    assert n >= 50 and counts["refused"] > 0 and counts["valid"] > 0, counts


# -------------------------------------------------------------------------------- recordings
PSD_SETTINGS = {"window": "hann", "nperseg": None, "t_start_s": 0.0, "f_max_hz": 4.0e4}
RECORDING_TOKENS = ["", "nan", "inf", "abc", "0", "-1", "5.7", "1e400", "0.5", "2", "3", "mm/s", "km/s",
                    "1,2", "deadbeef", "particle_01.csv", "../manifest.csv", "45", "90", " "]


def _perturb_folder(folder: Path, rng: np.random.Generator) -> str:
    files = sorted(p.name for p in folder.iterdir())
    name = files[int(rng.integers(len(files)))]
    path = folder / name
    lines = path.read_text(errors="replace").splitlines()
    op = int(rng.integers(9))
    i = int(rng.integers(len(lines))) if lines else 0
    token = RECORDING_TOKENS[int(rng.integers(len(RECORDING_TOKENS)))]
    if op == 0 and lines:  # one cell
        cells = lines[i].split(",")
        cells[int(rng.integers(len(cells)))] = token
        lines[i] = ",".join(cells)
    elif op == 1 and lines:
        del lines[i]
    elif op == 2 and lines:
        lines.insert(i, lines[i])
    elif op == 3 and len(lines) > i + 1:
        lines[i], lines[i + 1] = lines[i + 1], lines[i]
    elif op == 4:
        lines = lines[: int(rng.integers(len(lines) + 1))]
    elif op == 5:
        path.write_bytes(bytes(rng.integers(0, 256, size=64, dtype=np.uint8)))
        return f"garbage {name}"
    elif op == 6:
        path.unlink()
        return f"delete {name}"
    elif op == 7 and lines:
        lines[i] = lines[i] + "," + token
    else:
        lines = [line.replace("e-0", "e-1", 1) for line in lines]
    path.write_text("\n".join(lines) + "\n")
    return f"op {op} on {name} line {i} token {token!r}"


def test_fuzz_recordings(tmp_path: Path) -> None:
    rng = np.random.default_rng(SEED + 1)
    t = np.arange(200) / 1e5
    v = np.sin(2 * np.pi * 1.2e4 * t)[:, None] * np.array([1.0, 0.5, 0.2]) * 1e-4
    good = tmp_path / "good"
    rec_io.write_recordings(good, ex.acquire_chain(t, v, ex.LDVSettings(sampling_rate_hz=1e5, noise_mode="none")))
    chain = build_chain("three", [90.0, 40.0], Material(2187.0, 7.2e10, 0.17, 9e-3, 18e-3), 100.0,
                        Boundary(4.2e7, 1.5e8))
    start = time.perf_counter()
    counts = {"valid": 0, "refused": 0}
    for case in range(N_RECORDINGS):
        if time.perf_counter() - start > TIME_BUDGET_S:
            break
        folder = tmp_path / f"case{case}"
        shutil.copytree(good, folder)
        if rng.random() < 0.5:  # without checksums, so that the content checks are reached
            man = folder / "manifest.csv"
            man.write_text("\n".join(",".join(line.split(",")[:-1]) for line in man.read_text().splitlines()) + "\n")
        what = [_perturb_folder(folder, rng) for _ in range(int(rng.integers(1, 3)))]
        before = sorted(p.name for p in folder.iterdir())
        try:
            recs = rec_io.read_recordings(folder)
            a = ex.analyse_recordings(recs, chain, PSD_SETTINGS, {}, block_s=1e-4)
            assert np.all(np.isfinite(a.psd.psd)), (case, what)
        except rec_io.RecordingError as err:
            assert "Fix:" in str(err), (case, what, str(err))
            counts["refused"] += 1
        except ValueError as err:  # the measurement model's own refusals (particles 1..N)
            assert "particle" in str(err), (case, what, str(err))
            counts["refused"] += 1
        except Exception as err:  # noqa: BLE001
            pytest.fail(f"case {case} {what}: {type(err).__name__}: {err}")
        else:
            counts["valid"] += 1
        assert sorted(p.name for p in folder.iterdir()) == before  # the reader writes nothing
        shutil.rmtree(folder)
    n = counts["valid"] + counts["refused"]
    print(f"recordings fuzz: {n} cases ({counts}) in {time.perf_counter() - start:.1f} s")
    assert n >= 50 and counts["refused"] > 0, counts
