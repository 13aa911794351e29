"""Helpers for end-to-end tests: a private copy of the workflow with a tiny configuration,
and running the Snakemake CLI in it (never in the repository itself)."""
from __future__ import annotations

import copy
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake"]

#: A 5-particle chain with two scenes: a 3 ms chirp (one WSL; each job takes ~2 s, mostly
#: Python start-up) and a GMSP centred at its WSL1, at looser tolerances. They are added to the
#: shipped config.yaml, so other sections that name the paper's chain and scenes stay valid.
TINY_CHAIN: dict[str, Any] = {"n_particles": 5, "angles_deg": [90.0, 40.0, 90.0, 40.0]}
TINY_SCENES: dict[str, Any] = {
    "tiny_chirp": {
        "chain": "tiny",
        "excitation": {"kind": "chirp", "f_start_hz": 5000.0, "f_end_hz": 30000.0,
                       "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}},
        "duration_s": 0.003,
        "solver": {"rtol": 1.0e-6, "atol": 1.0e-6},
        "products": ["eigen", "psd", "wsl_peaks"],
    },
    "tiny_pulse": {
        "chain": "tiny",
        "excitation": {"kind": "gmsp", "f_center_hz": "WSL1", "fwhm_s": 8.2e-4,
                       "amplitude": {"displacement_m": 3.8e-9}},
        "duration_s": 0.003,
        "solver": {"rtol": 1.0e-6, "atol": 1.0e-6},
        "products": ["spacetime"],
    },
}


#: Targets of the tiny chirp scene (never the default target: that runs the paper's scenes).
TINY_TARGETS = ["results/wsl/psd_tiny_chirp.csv", "results/wsl/eigen_tiny_chirp.csv"]
#: (not results/tables/wsl_peaks.csv: it aggregates every wsl_peaks scene, the paper's too)


def tiny_config() -> dict[str, Any]:
    """The shipped config.yaml (as read, defaults not filled) plus the tiny chain and scenes."""
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    cfg["chains"]["tiny"] = copy.deepcopy(TINY_CHAIN)
    cfg["scenes"].update(copy.deepcopy(TINY_SCENES))
    return cfg


def workflow_copy(dst: Path, config: dict[str, Any] | str | None = None) -> Path:
    """Copy Snakefile, workflow/ and data_ref/ to ``dst``; write ``config`` (a dict, or YAML
    text taken as is) as its config.yaml (default: the tiny configuration)."""
    dst.mkdir(parents=True, exist_ok=True)
    shutil.copy2(ROOT / "Snakefile", dst / "Snakefile")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for d in ("workflow", "data_ref"):
        shutil.copytree(ROOT / d, dst / d, ignore=ignore, dirs_exist_ok=True)
    if config is None:
        config = tiny_config()
    text = config if isinstance(config, str) else yaml.safe_dump(config, sort_keys=False)
    (dst / "config.yaml").write_text(text)
    return dst


def snakemake(wd: Path, *args: str, timeout: float = 300, **kw: Any) -> subprocess.CompletedProcess[str]:
    """Run the Snakemake CLI in ``wd`` (the venv's snakemake, same interpreter as pytest)."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    return subprocess.run([*SNAKEMAKE, *args], cwd=wd, capture_output=True, text=True,
                          timeout=timeout, env=env, **kw)


def result_files(wd: Path) -> list[str]:
    """Every file under ``wd/results`` (relative paths, sorted)."""
    base = wd / "results"
    return sorted(str(p.relative_to(wd)) for p in base.rglob("*") if p.is_file()) if base.exists() else []
