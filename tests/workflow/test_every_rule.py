"""Every rule of the workflow runs under test, on a shrunken configuration, and its tables
are checked for their columns, finite values and verdicts (not only for existence).

One snakemake invocation in one module-scoped fixture (a private workflow copy,
``tests/wfcopy.py``): the paper's chain and scenes as shipped, with the studies shrunk
(sweep samples, noise levels, design grids, stability and work-precision durations) so that
the whole run takes minutes. Marked ``slow``.
"""
from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest
import yaml
from wfcopy import ROOT, result_files, snakemake, workflow_copy

pytestmark = pytest.mark.slow

TARGETS = [
    "results/tables/design_search_linear.csv", "results/tables/design_search_quadratic.csv",
    "results/tables/claims.csv", "results/tables/calibration.csv", "results/tables/model_error.csv",
    "results/tables/stability.csv", "results/tables/noise_sweep.csv", "results/tables/noise_sweep_summary.csv",
    "results/tables/angle_tolerance.csv", "results/tables/amplitude_sweep.csv",
    "results/tables/bloch_oscillations.csv", "results/tables/wsl_peaks.csv",
    "results/figures/fig3.png", "results/figures/fig4.png", "results/figures/fig5.png",
]


def shrunk_config() -> dict:
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    cfg = copy.deepcopy(cfg)
    wp = cfg["numerics"]["work_precision"]
    wp.update({"duration_s": 5.0e-4, "long_duration_s": 2.0e-3, "repeats": 3,
               "fast_rtols": [1.0e-6, 1.0e-8, 1.0e-10], "stiff_rtols": [1.0e-6, 1.0e-8],
               "scipy_rtols": {"DOP853": [1.0e-7]}, "symplectic_dt_s": {"yoshida4": [5.0e-7]}})
    cfg["numerics"]["stability"].update({"duration_s": 5.0e-4, "stiff_duration_s": 2.0e-4,
                                         "undamped_duration_s": 5.0e-3, "undamped_sweep_s": 1.0e-3})
    cfg["experiment"]["noise_sweep"].update({"snr_db": [20.0, -20.0], "seeds": 2})
    cfg["sweeps"]["angle_tolerance"]["default"] = {"half_widths_deg": [1.25], "seeds": [0],
                                                   "samples_per_seed": 40, "nonlinear_per_seed": 1}
    cfg["sweeps"]["amplitude"]["default"] = {"wsl": ["WSL1"], "drives": [0.0043, 0.9]}
    for name, d in cfg["designs"].items():  # grids of two or three points around the chosen design
        s = d.get("search")
        if not s:
            continue
        for key in ("f_b_start_hz", "f_b_mid_hz", "f_b_end_hz"):
            if key in s:
                s[key] = [d[key] - s[key][2], d[key] + s[key][2], s[key][2]]
        s["graded_contacts"] = [d["graded_contacts"]]
        if "soft_angle_deg" in s:
            s["soft_angle_deg"] = [d["soft_angle_deg"]]
    return cfg


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    wd = workflow_copy(tmp_path_factory.mktemp("every_rule"), shrunk_config())
    res = snakemake(wd, "--cores", "2", *TARGETS, timeout=1500)
    assert res.returncode == 0, res.stderr[-4000:]
    return wd


def table(wd, name: str) -> pd.DataFrame:
    return pd.read_csv(wd / "results" / "tables" / name, comment="#")


def assert_finite(df: pd.DataFrame, allow_nan: tuple[str, ...] = ()) -> None:
    for c in df.select_dtypes("number").columns:
        if c not in allow_nan:
            assert np.all(np.isfinite(df[c])), c
