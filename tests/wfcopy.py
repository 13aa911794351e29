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
#: Python start-up) and a GMSP centred at its WSL1. Paper material, F0 and end springs.
TINY_CONFIG: dict[str, Any] = {
    "material": {"density": 2187.0, "youngs_modulus": 7.2e10, "poisson_ratio": 0.17,
                 "radius": 9.0e-3, "height": 1.8e-2},
    "precompression_N": 100.0,
    "boundary": {"k_actuator_N_per_m": 4.2e7, "k_wall_N_per_m": 1.5e8},
    "damping_tau_s": 1.25e-2,
    "solver": {"method": "DOP853", "rtol": 1.0e-6, "atol": 1.0e-6, "dt_sample_s": 1.0e-6},
    "chains": {"tiny": {"n_particles": 5, "angles_deg": [90.0, 40.0, 90.0, 40.0]}},
    "scenes": {
        "tiny_chirp": {
            "chain": "tiny",
            "excitation": {"kind": "chirp", "f_start_hz": 5000.0, "f_end_hz": 30000.0,
                           "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}},
            "duration_s": 0.003,
            "products": ["eigen", "psd", "wsl_peaks"],
        },
        "tiny_pulse": {
            "chain": "tiny",
            "excitation": {"kind": "gmsp", "f_center_hz": "WSL1", "fwhm_s": 8.2e-4,
                           "amplitude": {"displacement_m": 3.8e-9}},
            "duration_s": 0.003,
            "products": ["spacetime"],
        },
    },
}

#: Targets of the tiny chirp scene (the default target also asks for other stages' figures,
#: which expect the paper's scene names).
TINY_TARGETS = ["results/tables/wsl_peaks.csv", "results/tables/eigenmodes_tiny.csv"]


def tiny_config() -> dict[str, Any]:
    return copy.deepcopy(TINY_CONFIG)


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
