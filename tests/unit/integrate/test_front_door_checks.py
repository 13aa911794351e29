"""What the front door refuses before it integrates, each with the key and the fix: a sampling
step longer than the record, a drive above the sampling Nyquist frequency, a pulse that outlasts
the record, a precompression whose static overlaps underflow (a bare ZeroDivisionError before)."""
from __future__ import annotations

import pytest
from helpers.paper import paper_problem

from granular_wsl.integrate import Solver, simulate, simulate_batch
from granular_wsl.physics import Chirp, GaussianPulse, Material, build_chain
from granular_wsl.physics.params import Boundary


@pytest.fixture(scope="module")
def paper():
    return paper_problem(duration_s=2e-3)


@pytest.mark.parametrize("front_door", ["simulate", "simulate_batch"])
def test_a_sampling_step_longer_than_the_record_is_refused(paper, front_door):
    # before: one sample (t = 0) came back, the run "succeeded"
    chain, exc, model = paper
    solver = Solver(dt_sample_s=3e-3)
    with pytest.raises(ValueError, match=r"solver.dt_sample_s = 0.003 s is longer than duration_s = 0.002 s.*Fix"):
        if front_door == "simulate":
            simulate(chain, exc, model, solver, 2e-3)
        else:
            simulate_batch([chain], [exc], model, solver, 2e-3)


@pytest.mark.parametrize("drive", [GaussianPulse(1e-9, 30e3, 0.2e-3), Chirp(1e-9, 5e3, 30e3, 2e-3)],
                         ids=["gmsp", "chirp"])
def test_a_drive_above_the_sampling_nyquist_frequency_is_refused(paper, drive):
    # dt_sample 2e-5 s: Nyquist 25 kHz, below the 30 kHz drive (+3/FWHM for the pulse)
    chain, _, model = paper
    with pytest.raises(ValueError, match=r"above the Nyquist frequency 25000 Hz of solver.dt_sample_s.*Fix: "
                                         r"solver.dt_sample_s <= "):
        simulate(chain, drive, model, Solver(dt_sample_s=2e-5), 2e-3)


def test_a_drive_below_nyquist_runs(paper):
    chain, _, model = paper
    # 20 kHz + 3/FWHM = 23 kHz < 25 kHz
    sim = simulate(chain, GaussianPulse(1e-9, 20e3, 1e-3, delay_s=0.0), model, Solver(dt_sample_s=2e-5), 2e-3)
    assert sim.t.size == 101


def test_a_pulse_outlasting_the_record_is_refused(paper):
    # a GMSP of 10 ms FWHM in a 2 ms record (issue 21, item 8): centre at 20 ms, over at 40 ms
    chain, _, model = paper
    with pytest.raises(ValueError, match=r"t0 \+ 2 FWHM = 0.04 s, after the record ends \(duration_s = 0.002 s\)"):
        simulate(chain, GaussianPulse(1e-9, 20e3, 10e-3), model, Solver(), 2e-3)


@pytest.mark.parametrize("f0", [5e-324, 1e-310])
def test_an_underflowing_precompression_is_a_clear_error(config, f0):
    # before: simulate raised a bare ZeroDivisionError in the compiled path's 1/delta_actuator
    mat = Material.from_config(config["material"])
    with pytest.raises(ValueError, match=r"precompression_N = .* gives a static overlap .* Fix"):
        build_chain("paper", config["chains"]["paper"]["angles_deg"], mat, f0, Boundary.from_config(config["boundary"]))


def test_the_smallest_normal_overlap_is_accepted(paper):
    # F0 = 1e-3 N (the stability suite's weak chain) and 1e-200 N build: overlaps are normal floats
    chain, _, _ = paper
    assert chain.with_(precompression_N=1e-200).delta_actuator > 0
