"""Every simulation knows its own error (integrate.accuracy): each run estimates its velocity
error, meets ``Solver.max_rel_error`` (refined or refused with the fix), records what it was
asked and what it achieved, and ``simulate_batch`` gives every chain ``simulate``'s answer.

Every error is judged against an independent tight run (the compiled DOP853 at rtol 1e-13, whose
own error is < 1e-9 on these problems: the difference to rtol 1e-12 is measured in each test
that needs it), on the paper's chain and on chains that are not the paper's."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import yaml
from helpers.paper import ROOT, paper_problem

from granular_wsl.analysis.errors import rel_velocity_error
from granular_wsl.integrate import METHODS, Solver, SimulationError, simulate, simulate_batch
from granular_wsl.integrate.methods import DEFAULT_METHOD
from granular_wsl.physics import Boundary, GaussianPulse, Material, Model, build_chain, hertz_beta, max_frequency_hz
from granular_wsl.physics.motion import contacts_open_fraction
from granular_wsl.pipeline.config import resolve_scene
from granular_wsl.pipeline.simulation import run_scene

STEEL = Material(density=7850.0, youngs_modulus=2.0e11, poisson_ratio=0.29, radius=6.0e-3, height=1.0e-2)


def steel_problem(duration_s: float = 1.5e-3, n: int = 9, f0: float = 20.0):
    """Not the paper's chain: steel, 9 particles, F0 = 20 N, a GMSP at 80 % of the top mode."""
    chain = build_chain("steel", [90.0, 25.0] * ((n - 1) // 2) + [90.0] * ((n - 1) % 2), STEEL, f0,
                        Boundary(k_actuator=3e7, k_wall=8e7))
    fc = 0.8 * max_frequency_hz(chain)
    exc = GaussianPulse(1e-3 * float(chain.delta.min()), fc, min(6 / fc, duration_s / 5))
    return chain, exc, Model("hertz", 5e-3)


def reference(chain, exc, model, duration_s, rtol=1e-13):
    return simulate(chain, exc, model, Solver(DEFAULT_METHOD, rtol, rtol, max_rel_error=None), duration_s)


def test_solver_defaults_to_the_documented_method_and_target():
    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "solver.schema.yaml").read_text())
    assert Solver().method == DEFAULT_METHOD == schema["properties"]["method"]["default"] == "dop853-numba"
    assert Solver().max_rel_error == schema["properties"]["max_rel_error"]["default"] == 1e-6
    assert Solver.from_config({"method": "auto", "rtol": 1e-8, "atol": 1e-8, "dt_sample_s": 1e-6}).max_rel_error == 1e-6


@pytest.mark.parametrize("bad", [0.0, -1e-6, math.nan, "1e-6"])
def test_a_target_that_is_not_a_positive_number_is_refused(bad):
    with pytest.raises(ValueError, match="max_rel_error"):
        Solver(max_rel_error=bad)


@pytest.mark.parametrize("method", ["dop853-numba", "radau-numba", "auto", "DOP853", "RK45", "Radau", "yoshida4",
                                    "verlet"])
def test_every_method_estimates_its_error_on_a_chain_not_the_papers(method):
    chain, exc, model = steel_problem()
    fixed = method in ("verlet", "yoshida4")
    if fixed:
        model = Model("hertz", None)
    target = 1e-3 if method == "verlet" else 1e-6
    solver = Solver(method, 1e-7, 1e-7, fixed_step_s=1.25e-7 if fixed else None, max_rel_error=target)
    sim = simulate(chain, exc, model, solver, 1.5e-3)
    ref = reference(chain, exc, model, 1.5e-3)
    true = rel_velocity_error(sim.v, ref.v)
    assert sim.error_method and sim.max_rel_error == target and sim.rtol_requested == 1e-7
    assert sim.error_estimate <= target and true <= target, (sim.routing, sim.error_method)
    # the estimate is the error, not just a bound: within 0.5x-2x of the measured one (the property
    # test's spread on random systems is 0.3-1.4); the reference is ~1e-10 here
    assert 0.5 <= true / sim.error_estimate <= 2.0, (true, sim.error_estimate, sim.error_method)
    assert sim.accuracy()["error_estimate"] == sim.error_estimate


@pytest.mark.parametrize("method", ["dop853-numba", "radau-numba", "DOP853"])
def test_open_contacts_refine_every_adaptive_method(method):
    # F0 = 1e-3 N under the paper's drive: contacts open in ~5 % of contact-samples, and at rtol
    # 1e-8 dop853-numba's velocity error is 0.55 (measured against rtol 1e-13, below)
    chain, exc, model = paper_problem(duration_s=2e-3)
    weak = chain.with_(precompression_N=1e-3)
    sim = simulate(weak, exc, model, Solver(method, 1e-8, 1e-8), 2e-3)
    ref = reference(weak, exc, model, 2e-3)
    assert contacts_open_fraction(weak, ref.u) > 0.01  # Hertz contacts alone
    assert "contacts open" in sim.routing and sim.rtol <= 1e-10 and sim.n_refinements >= 1
    assert rel_velocity_error(sim.v, ref.v) <= 1e-6 and sim.error_estimate <= 1e-6


def test_a_run_over_its_target_is_refined_and_says_so():
    # steel chain, 8 ms GMSP at rtol 1e-7: error ~1e-5 at the asked tolerance
    chain, exc, model = steel_problem(duration_s=8e-3)
    asked = Solver(DEFAULT_METHOD, 1e-7, 1e-7, max_rel_error=None)
    as_asked = rel_velocity_error(simulate(chain, exc, model, asked, 8e-3).v, reference(chain, exc, model, 8e-3).v)
    assert as_asked > 1e-6  # the target below is missed as asked
    sim = simulate(chain, exc, model, replace(asked, max_rel_error=1e-6), 8e-3)
    assert sim.n_refinements >= 1 and "re-run at rtol" in sim.routing and sim.rtol < 1e-7
    assert sim.rtol_requested == 1e-7 and "re-run" in sim.refinement
    assert rel_velocity_error(sim.v, reference(chain, exc, model, 8e-3).v) <= 1e-6


def test_a_run_within_its_target_is_the_run_as_asked():
    # the estimate is extra information: nothing refined, the trajectory is the method's own run
    chain, exc, model = paper_problem(duration_s=2e-3)
    solver = Solver(DEFAULT_METHOD, 1e-8, 1e-8)
    sim = simulate(chain, exc, model, solver, 2e-3)
    plain = METHODS[DEFAULT_METHOD].runner()(chain, exc, model, solver, 2e-3)
    assert sim.refinement == "" and sim.routing == "as requested" and sim.rtol == 1e-8
    assert np.array_equal(sim.v, plain.v) and np.array_equal(sim.u, plain.u)
    assert 0 < sim.error_estimate <= 1e-6


def test_a_fixed_step_run_over_its_target_is_refused_with_the_step():
    chain, exc, model = steel_problem()
    solver = Solver("verlet", fixed_step_s=1e-6, max_rel_error=1e-8)
    with pytest.raises(SimulationError, match=r"fixed_step_s <= .* s, or an adaptive method"):
        simulate(chain, exc, Model("hertz", None), solver, 1.5e-3)


def test_an_unreachable_target_fails_with_the_fix():
    chain, exc, model = steel_problem()
    with pytest.raises(SimulationError, match=r"max_rel_error = 1e-14 after refining .* Fix: solver.max_rel_error"):
        simulate(chain, exc, model, Solver(DEFAULT_METHOD, 1e-8, 1e-8, max_rel_error=1e-14), 1.5e-3)


def test_estimate_only_and_no_estimate():
    chain, exc, model = steel_problem(duration_s=8e-3)
    only = simulate(chain, exc, model, Solver(DEFAULT_METHOD, 1e-7, 1e-7, max_rel_error=math.inf), 8e-3)
    assert only.refinement == "" and only.rtol == 1e-7 and 1e-6 < only.error_estimate < math.inf
    none = simulate(chain, exc, model, Solver(DEFAULT_METHOD, 1e-7, 1e-7, max_rel_error=None), 8e-3)
    assert math.isnan(none.error_estimate) and "not estimated" in none.error_method
    assert np.array_equal(only.v, none.v)


def test_output_buffers_hold_the_kept_run_after_a_refinement():
    chain, exc, model = steel_problem(duration_s=8e-3)
    solver = Solver(DEFAULT_METHOD, 1e-7, 1e-7)
    fresh = simulate(chain, exc, model, solver, 8e-3)
    assert fresh.n_refinements >= 1
    u, v = np.empty_like(fresh.u), np.empty_like(fresh.v)
    sim = simulate(chain, exc, model, solver, 8e-3, out=(u, v))
    assert sim.u is u and sim.v is v and np.array_equal(v, fresh.v) and sim.error_estimate == fresh.error_estimate


@pytest.mark.parametrize("method", ["auto", DEFAULT_METHOD])
def test_simulate_batch_gives_every_chain_simulates_answer(method):
    # the paper's chain at F0 = 1e-3 N (contacts open; today's batch: error 0.92), the paper's
    # chain, and a steel chain run over its target: each row is simulate's run bit for bit (lanes = 1)
    chain, exc, model = paper_problem(duration_s=2e-3)
    weak = chain.with_(precompression_N=1e-3)
    steel, s_exc, _ = steel_problem(n=chain.n_particles, duration_s=2e-3)
    chains, excs = [weak, chain, steel], [exc, exc, s_exc]
    solver = Solver(method, 1e-8, 1e-8)
    res = simulate_batch(chains, excs, model, solver, 2e-3, lanes=1)
    for m, (c, e) in enumerate(zip(chains, excs)):
        sim = simulate(c, e, model, solver, 2e-3)
        assert np.array_equal(res.v[m], sim.v), m
        assert (res.method[m], res.rtol[m], res.atol[m], res.routing[m]) == (sim.solver, sim.rtol, sim.atol, sim.routing)
        assert res.error_estimate[m] == sim.error_estimate and res.n_refinements[m] == sim.n_refinements
    ref = reference(weak, exc, model, 2e-3)
    assert rel_velocity_error(res.v[0], ref.v) <= 1e-6 and "contacts open" in res.routing[0]
    assert res.max_rel_error == 1e-6


def test_lock_step_batch_meets_the_target_per_chain():
    chain, exc, model = paper_problem(duration_s=2e-3)
    chains = [chain, chain.with_(precompression_N=1e-3), chain.with_(precompression_N=400.0)]
    res = simulate_batch(chains, [exc] * 3, model, Solver(DEFAULT_METHOD, 1e-8, 1e-8), 2e-3, lanes=16)
    for m, c in enumerate(chains):
        assert rel_velocity_error(res.v[m], reference(c, exc, model, 2e-3).v) <= 1e-6, res.routing[m]
        assert res.error_estimate[m] <= 1e-6


def test_a_record_subset_is_estimated_on_every_particle():
    chain, exc, model = paper_problem(duration_s=2e-3)
    solver = Solver(DEFAULT_METHOD, 1e-8, 1e-8)
    full = simulate_batch([chain], [exc], model, solver, 2e-3, lanes=1)
    part = simulate_batch([chain], [exc], model, solver, 2e-3, record=[0, 20], lanes=1)
    assert np.array_equal(part.v[0], full.v[0][:, [0, 20]]) and part.error_estimate[0] == full.error_estimate[0]


def test_the_simulate_job_stores_the_accuracy_record(config):
    # pipeline.simulation.run_scene: the attributes of results/sims/<scene>.h5
    sc = resolve_scene(config, "chirp")
    sc = {**sc, "duration_s": 2e-3, "excitation": {**sc["excitation"], "sweep_s": 2e-3}}
    table = pd.DataFrame({"angle_deg": config["chains"]["paper"]["angles_deg"]})
    mat = Material.from_config(config["material"])
    table["beta"] = [hertz_beta(a, mat) for a in table["angle_deg"]]
    sim, attrs = run_scene(sc, table)
    for key in ("error_estimate", "error_method", "max_rel_error", "refinement", "n_refinements",
                "open_contact_fraction", "rtol_requested", "atol_requested", "routing"):
        assert key in attrs, key
    assert attrs["max_rel_error"] == 1e-6 and attrs["error_estimate"] == sim.error_estimate <= 1e-6


def test_the_compiled_open_contact_count_is_numpys():
    # accuracy.open_contact_fraction counts in one compiled pass; the count must be NumPy's
    # (subtract, then compare), ties at exactly -delta and NaN included, on a chain not the paper's
    from granular_wsl.integrate.accuracy import open_contact_fraction

    steel = Material(density=7850.0, youngs_modulus=2.0e11, poisson_ratio=0.29, radius=0.01, height=0.02)
    chain = build_chain("steel_11", np.resize([90.0, 60.0], 11), steel, 20.0, Boundary(k_actuator=1e8, k_wall=1e8))
    rng = np.random.default_rng(7)
    n_t, n = 400, chain.n_particles
    u = rng.normal(0.0, 2.0 * chain.delta.max(), (n_t, n))
    u0 = rng.normal(0.0, 2.0 * chain.delta_actuator, n_t)
    u[5, 3] = u[5, 4] - chain.delta[3]  # a contact exactly at the opening threshold
    u[6, -1] = -chain.delta_wall
    u0[7] = u[7, 0] - chain.delta_actuator
    u[8, 2] = np.nan
    for arr_u, arr_u0 in ((u, u0), (np.asfortranarray(u), u0[::-1].copy()[::-1])):  # C and other layouts
        n_open = (np.count_nonzero(np.subtract(arr_u[:, :-1], arr_u[:, 1:]) <= -chain.delta)
                  + np.count_nonzero(np.subtract(arr_u0, arr_u[:, 0]) <= -chain.delta_actuator)
                  + np.count_nonzero(arr_u[:, -1] <= -chain.delta_wall))
        assert 0 < n_open < n_t * (n + 1)
        assert open_contact_fraction(chain, Model("hertz", None), arr_u, arr_u0) == n_open / (n_t * (n + 1))
    assert open_contact_fraction(chain, Model("linear", None), u, u0) == 0.0
