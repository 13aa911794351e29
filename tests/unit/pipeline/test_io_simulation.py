"""A simulation written by ``pipeline.io.write_simulation`` reads back with what it achieved: the
accuracy record and the routing, not only the trajectory (a reader would otherwise meet a run
with no error estimate and no target, and could not tell a checked run from an unchecked one)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from granular_wsl import integrate
from granular_wsl.physics.chain import ChainFactory
from granular_wsl.physics.excitation import Chirp
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_simulation, write_simulation

STEEL = Material(7850.0, 2.0e11, 0.29, 9.5e-3, 19.0e-3)  # not the paper's quartz


@pytest.fixture(scope="module")
def steel_run():
    # a 9-particle steel chain at F0 = 20 N (not the paper's system), chirp to 40 kHz
    chain = ChainFactory(STEEL, 20.0, Boundary(4e7, 4e8)).chain([90.0, 30.0] * 4)
    exc = Chirp(2e-9, 5e3, 40e3, 1.5e-3, 0.2e-3)
    return integrate.simulate(chain, exc, Model("hertz", 5e-3), integrate.Solver(), 2e-3)


def test_the_accuracy_record_and_routing_survive_the_file(steel_run, tmp_path):
    sim = steel_run
    assert math.isfinite(sim.error_estimate) and sim.error_estimate <= 1e-6 and sim.routing
    write_simulation(tmp_path / "s.h5", sim, {})
    back, attrs = read_simulation(tmp_path / "s.h5")
    assert back.accuracy() == sim.accuracy()
    assert back.routing == sim.routing and back.max_rel_error == sim.max_rel_error == 1e-6
    np.testing.assert_array_equal(back.v, sim.v)


def test_the_callers_attributes_win_and_an_unchecked_run_stays_unchecked(steel_run, tmp_path):
    from dataclasses import replace

    unchecked = replace(steel_run, error_estimate=math.nan, max_rel_error=None, error_method="")
    write_simulation(tmp_path / "u.h5", unchecked, {"error_method": "caller's note"})
    back, attrs = read_simulation(tmp_path / "u.h5")
    assert back.max_rel_error is None and math.isnan(back.error_estimate)
    assert back.error_method == attrs["error_method"] == "caller's note"
