"""A designed chain as a scene's chain, end to end: design_chain -> simulate -> bloch ->
bloch_table, for a design and one based on it at a coarser angle resolution (a private copy of
the workflow, started when collection ends so that it runs beside the tests before it)."""
from __future__ import annotations

import functools

import numpy as np
import pandas as pd
import pytest
from wfcopy import background, scratch, start_early, workflow_copy

pytestmark = pytest.mark.slow

DESIGNED_CONFIG = {
    "material": {"density": 2187.0, "youngs_modulus": 7.2e10, "poisson_ratio": 0.17,
                 "radius": 9e-3, "height": 1.8e-2},
    "precompression_N": 100.0,
    "boundary": {"k_actuator_N_per_m": 4.2e7, "k_wall_N_per_m": 1.5e8},
    "damping_tau_s": 1.25e-2,
    # numerics.smk reads chains.paper at parse time (as of 8506e7d), so a chain of that name
    "chains": {"paper": {"angles_deg": [90, 40, 90, 40]}},
    "designs": {"tilt": {"profile": "linear", "f_b_start_hz": 19000.0, "f_b_end_hz": 17000.0,
                         "n_contacts": 8, "graded_contacts": "odd", "paper_claim": "linear"},
                "tilt_r": {"based_on": "tilt", "angle_resolution_deg": 2.5}},
    "scenes": {s: {"chain": c, "duration_s": 0.016, "products": ["bloch"],
                   "excitation": {"kind": "gmsp", "f_center_hz": 18000.0,
                                  "amplitude": {"displacement_m": 3.8e-9}}}
               for s, c in (("bo", "tilt"), ("bo_r", "tilt_r"))},
}


@functools.lru_cache(maxsize=1)
def _designed_run():
    """The designed chains' run (a private copy of the workflow), started when collection ends
    (tests/conftest.py), so that it runs beside the tests before this one."""
    wd = workflow_copy(scratch("granular-wsl-designed-"), DESIGNED_CONFIG)
    return background(wd, ["--cores", "2", "results/tables/bloch_oscillations.csv"], 600,
                      label="designed chains").start()


start_early("designed_run", _designed_run)


@pytest.fixture
def designed_run():
    return _designed_run()


def test_designed_chain_through_snakemake(designed_run) -> None:
    """A small design (8 contacts) as a scene's chain: design_chain -> simulate -> bloch_table."""
    res = designed_run.result()
    assert res.returncode == 0, res.stdout[-3000:]
    wd = designed_run.wd
    t = pd.read_csv(wd / "results/tables/bloch_oscillations.csv", comment="#").set_index("scene")
    assert list(t.index) == ["bo", "bo_r"]
    assert t.loc["bo_r", "angle_resolution_deg"] == 2.5 and np.isnan(t.loc["bo", "angle_resolution_deg"])
    assert (t["paper_bo_period_s"] == 2.43e-3).all()
    ch = pd.read_csv(wd / "results/chains/tilt_r.csv", comment="#")
    assert len(ch) == 8 and np.allclose(ch["angle_deg"] / 2.5, np.round(ch["angle_deg"] / 2.5))
    # the simulated (Hertz) period agrees with 1/Delta f of the linear modes
    assert abs(t.loc["bo", "bo_period_s"] - t.loc["bo", "bo_period_eigen_s"]) < 2 * t.loc["bo", "bo_period_uncertainty_s"]
