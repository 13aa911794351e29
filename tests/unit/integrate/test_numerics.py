"""Verification pieces: energy, the symplectic integrator, stiffness routing, gaps, the
work-precision table helpers, and the lock-step batch."""
from __future__ import annotations

import numpy as np
import pytest
from helpers.paper import paper, paper_problem

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import compiled, stiffness, symplectic
from granular_wsl.physics import energy, motion
from granular_wsl.physics.excitation import with_amplitude
from granular_wsl.studies import work_precision


@pytest.fixture(scope="module")
def undamped():
    chain, exc, _ = paper_problem(duration_s=1e-3)  # chirp over the first 1 ms
    return chain, exc, motion.Model("hertz", None)


def test_energy_is_the_potential_of_the_compiled_forces(undamped):
    # independent check of energy.energy: -dH/du (central differences) equals m * (u'' of the rhs)
    chain, exc, model = undamped
    rng = np.random.default_rng(2)
    n = chain.n_particles
    u = rng.normal(0, 2e-7, n)
    y = np.r_[u, np.zeros(n)]
    acc = compiled.rhs_compiled(chain, exc, model, 5e-3, y)[n:]  # t > sweep: u0 = 0
    h = 1e-12
    grad = np.empty(n)
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        grad[i] = (energy(chain, model, u + e, np.zeros(n))[0]
                   - energy(chain, model, u - e, np.zeros(n))[0]) / (2 * h)
    assert np.allclose(-grad, chain.mass * acc, rtol=1e-5, atol=1e-6 * np.abs(chain.mass * acc).max())


def test_energy_is_conserved_after_the_drive(undamped):
    # Eq. (4) without damping and with u0 = 0 conserves H: DOP853 at rtol 1e-10 drifts < 1e-8
    chain, exc, model = undamped
    sim = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-10, 1e-10), 5e-3)
    assert errors.energy_drift(sim, chain, model, exc.sweep_s) < 1e-8


def test_symplectic_energy_error_is_bounded_and_order_four(undamped):
    chain, exc, model = undamped
    ref = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-12, 1e-12), 3e-3)
    errs = []
    for dt in (1e-6, 0.5e-6):
        s = symplectic.simulate_symplectic(chain, exc, model, dt, 3e-3, order=4)
        errs.append(errors.rel_velocity_error(s.v, ref.v))
        H = energy(chain, model, s.u, s.v, s.u0)[s.t >= exc.sweep_s]
        first, second = np.ptp(H[: H.size // 2]), np.ptp(H[H.size // 2:])
        assert second < 2 * first + 1e-12 * H[0]  # bounded oscillation, no secular growth
    assert 10 < errs[0] / errs[1] < 24  # 2^4 = 16 for a 4th-order method
    verlet = [errors.rel_velocity_error(symplectic.simulate_symplectic(chain, exc, model, dt, 3e-3, order=2).v, ref.v)
              for dt in (1e-6, 0.5e-6)]
    assert 3 < verlet[0] / verlet[1] < 5  # 2^2 = 4


def test_symplectic_refuses_damping(undamped):
    chain, exc, _ = undamped
    with pytest.raises(ValueError, match="undamped"):
        symplectic.simulate_symplectic(chain, exc, motion.Model("hertz", 12.5e-3), 1e-6, 1e-4)


def test_stability_constants_match_the_tableau():
    real, imag = stiffness.dop853_stability_limits(step=1e-3)
    assert real == pytest.approx(6.39, abs=0.02) and stiffness.R_REAL_DOP853 <= real + 0.01
    assert imag == pytest.approx(5.96, abs=0.02) and stiffness.R_IMAG_DOP853 <= imag


def test_stiffness_is_detected_and_routed():
    chain, exc, model = paper_problem(duration_s=0.5e-3)
    solver = integrate.Solver("auto", 1e-8, 1e-8)
    method, info, _ = stiffness.choose_method(chain, model, exc, solver, 0.5e-3)
    assert method == "dop853-numba" and not info.stiff
    method, info, reason = stiffness.choose_method(chain, motion.Model("hertz", 1e-8), exc, solver, 0.5e-3)
    assert method == "radau-numba" and info.stiff and "stiff" in reason
    # damping rate 1e8/s: explicit step limited to 6.4/|lambda| ~ 6.4e-8 s
    assert info.h_stability_s == pytest.approx(6.4e-8, rel=0.01)
    method, info, _ = stiffness.choose_method(chain.with_(k_wall=1e12), model, exc, solver, 0.5e-3)
    assert method == "radau-numba"  # the 1.6 MHz wall mode limits the step 9x below accuracy


def test_explicit_method_on_stiff_problem_stops_with_a_fix():
    chain, exc, _ = paper_problem(duration_s=0.5e-3)
    with pytest.raises(integrate.SimulationError, match="radau-numba"):
        stiffness.choose_method(chain, motion.Model("hertz", 1e-8), exc,
                               integrate.Solver("dop853-numba", 1e-8, 1e-8), 10.0, max_explicit_steps=1e5)


def test_nan_stiffness_is_refused_before_routing():
    chain, exc, model = paper_problem(duration_s=0.5e-3)
    beta = chain.beta.copy()
    beta[0] = np.nan
    with pytest.raises(ValueError, match="contact 1"):
        stiffness.choose_method(chain.with_(beta=beta), model, exc, integrate.Solver("auto"), 0.5e-3)


def test_gap_runs_are_refined_and_converge():
    # F0 = 1e-3 N under the paper's drive opens contacts; at rtol 1e-8 the point-wise error is
    # large (measured 0.55), the refined run (rtol 1e-10) agrees with rtol 1e-12 to < 1e-5
    chain, exc, model = paper_problem(duration_s=2e-3)
    weak = chain.with_(precompression_N=1e-3)
    sim = integrate.simulate(weak, exc, model, integrate.Solver("auto", 1e-8, 1e-8), 2e-3)
    assert "contacts open" in sim.routing and sim.rtol == pytest.approx(1e-10)
    ref = integrate.simulate(weak, exc, model, integrate.Solver("dop853-numba", 1e-12, 1e-12), 2e-3)
    assert errors.rel_velocity_error(sim.v, ref.v) < 1e-5
    assert motion.contacts_open_fraction(weak, ref.u) > 0.01


def test_lock_step_batch_meets_the_tolerance():
    chain, exc, model = paper_problem(duration_s=2e-3)
    excs = [with_amplitude(exc, a * exc.amplitude_m) for a in (0.5, 1.0, 2.0)]
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8)
    res = integrate.simulate_batch([chain] * 3, excs, model, solver, 2e-3, lanes=4)  # a group of 3 in 4 lanes
    for m in range(3):
        ref = integrate.simulate(chain, excs[m], model, integrate.Solver("dop853-numba", 1e-12, 1e-12), 2e-3)
        assert errors.rel_velocity_error(res.v[m], ref.v) < 1e-6


def test_solver_error_hz_reads_the_table():
    rows = [{"method": "dop853-numba", "problem": "damped", "rtol": r, "wsl_freq_error_hz": e}
            for r, e in ((1e-6, 3.0), (1e-8, 0.006), (1e-10, 2e-5))]
    assert errors.solver_error_hz(rows, "dop853-numba", 1e-8) == 0.006
    assert errors.solver_error_hz(rows, "dop853-numba", 3e-9) == 0.006  # conservative: next looser row
    with pytest.raises(ValueError, match="no work-precision row"):
        errors.solver_error_hz(rows, "dop853-numba", 1e-4)
    with pytest.raises(ValueError, match="RK45"):
        errors.solver_error_hz(rows, "RK45", 1e-8)


def test_rel_velocity_error_checks_shapes():
    with pytest.raises(ValueError, match="shape"):
        errors.rel_velocity_error(np.zeros((3, 2)), np.ones((3, 3)))
    assert errors.rel_velocity_error(np.array([1.0, 2.0]), np.array([1.0, 4.0])) == 0.5


def test_solver_error_hz_prefers_the_long_problem_and_accepts_solver_names():
    rows = [{"method": "dop853-numba", "problem": p, "rtol": 1e-8, "wsl_freq_error_hz": e}
            for p, e in (("damped", 0.006), ("damped_long", 2.5e-4))]
    assert errors.solver_error_hz(rows, "granular_wsl.fast.dop853-numba", 1e-8) == 2.5e-4
    assert errors.solver_error_hz(rows, "dop853-numba", 1e-8, problem="damped") == 0.006


def test_analytic_jacobian_matches_finite_differences():
    # make_jacobian against central differences of the Python right-hand side, with one
    # contact open (its stiffness must drop to zero) and dense/sparse forms
    chain, exc, model = paper_problem(duration_s=1e-3)
    rhs = motion.make_rhs(chain, exc, model)
    n = chain.n_particles
    rng = np.random.default_rng(0)
    y = np.r_[rng.normal(0, 2e-8, n), rng.normal(0, 1e-3, n)]
    y[5] -= 2 * chain.delta[5]  # contact 6 open
    for sparse in (False, True):
        J = motion.make_jacobian(chain, exc, model, sparse=sparse)(0.3e-3, y)
        J = J.toarray() if sparse else J
        fd = np.empty_like(J)
        for k in range(2 * n):
            e = np.zeros(2 * n)
            e[k] = 1e-6 * (chain.delta.min() if k < n else 1e-3)
            fd[:, k] = (rhs(0.3e-3, y + e) - rhs(0.3e-3, y - e)) / (2 * e[k])
        assert np.max(np.abs(J - fd)) <= 1e-8 * np.max(np.abs(J))
    assert J[n + 6, 5] == 0.0 and J[n + 5, 6] == 0.0  # the open contact couples nothing
    assert J[n + 5, 4] > 0.0  # its closed neighbour does


@pytest.mark.parametrize("method,bound", [("Radau", 1e-4), ("BDF", 1e-4), ("LSODA", 3e-2)])
def test_implicit_scipy_runs_use_the_jacobian_and_agree(method, bound):
    # the SciPy implicit methods get make_jacobian and count its evaluations; on a stiff chain
    # (k_wall = 1e12 N/m, period of the wall contact ~ 1e-7 s) LSODA switches to its BDF
    # mode, so every method must evaluate it, and all agree with the compiled Radau IIA
    chain, exc, model = paper_problem(duration_s=1e-3)
    stiff = chain.with_(k_wall=1e12)
    ref = integrate.simulate(stiff, exc, model, integrate.Solver("radau-numba", 1e-9, 1e-9), 0.2e-3)
    sim = integrate.simulate(stiff, exc, model, integrate.Solver(method, 1e-7, 1e-7), 0.2e-3)
    assert sim.extra["n_jac"] >= 1
    # (LSODA at atol 1e-7 m/s: ~1 % error, at the wall-end particle whose velocity is ~atol)
    assert errors.rel_velocity_error(sim.v, ref.v) < bound


@pytest.mark.parametrize("case", ["k_wall_1e12", "tau_1e-8", "linear", "undamped"])
def test_radau_numba_agrees_with_the_reference_radau(case):
    # the compiled Radau IIA (granular_wsl.radau: SciPy's algorithm, tridiagonal solves) against
    # SciPy's Radau on the Python rhs: the same steps and states to rounding
    from granular_wsl.integrate import radau

    radau._check_tableau()
    chain, exc, model = paper_problem(duration_s=1e-3)
    c, m = {"k_wall_1e12": (chain.with_(k_wall=1e12), model), "tau_1e-8": (chain, motion.Model("hertz", 1e-8)),
            "linear": (chain, motion.Model("linear", 12.5e-3)), "undamped": (chain, motion.Model("hertz", None))}[case]
    a = integrate.simulate(c, exc, m, integrate.Solver("radau-numba", 1e-8, 1e-8), 0.3e-3)
    b = integrate.simulate(c, exc, m, integrate.Solver("Radau", 1e-8, 1e-8), 0.3e-3)
    assert a.solver == "radau-numba" and b.solver == "scipy.Radau"
    assert abs(a.n_steps - b.n_steps) <= 2
    assert errors.rel_velocity_error(a.v, b.v) < 1e-7
    assert np.max(np.abs(a.u - b.u)) < 1e-7 * np.max(np.abs(b.u))
    chain, exc, model = paper_problem(duration_s=1e-3)
    with pytest.raises(ValueError, match="dop853-numba"):
        integrate.simulate_batch([chain], [exc], model, integrate.Solver("radau-numba"), 1e-4)


def test_symplectic_methods_run_through_dynamics_simulate():
    chain, exc, _ = paper_problem(duration_s=1e-3)
    undamped = motion.Model("hertz", None)
    # the accuracy target of the check below (the estimate, Richardson with order <= 2 under a chirp,
    # is 2.7e-6 for a true error of 5.3e-7: over the default 1e-6 target, this run would be refused)
    via_simulate = integrate.simulate(chain, exc, undamped,
                                      integrate.Solver("yoshida4", fixed_step_s=0.25e-6, max_rel_error=1e-5), 1e-3)
    direct = symplectic.simulate_symplectic(chain, exc, undamped, 0.25e-6, 1e-3, order=4)
    assert np.array_equal(via_simulate.v, direct.v) and via_simulate.solver.endswith("yoshida4")
    ref = integrate.simulate(chain, exc, undamped, integrate.Solver("dop853-numba", 1e-12, 1e-12), 1e-3)
    assert errors.rel_velocity_error(via_simulate.v, ref.v) < 1e-5
    with pytest.raises(ValueError, match="fixed_step_s"):
        integrate.Solver("verlet")
    with pytest.raises(ValueError, match="undamped"):
        integrate.simulate(chain, exc, motion.Model("hertz", 12.5e-3),
                          integrate.Solver("verlet", fixed_step_s=0.25e-6), 1e-3)


def test_compiled_tangent_stiffness_matches_the_reference():
    # _radau_linear.tangent (compiled, per unit mass) against motion.tangent_stiffness (NumPy), with
    # an open contact and an open wall spring
    from granular_wsl.integrate import _radau_linear

    chain, exc, model = paper_problem(duration_s=1e-3)
    rng = np.random.default_rng(2)
    u = rng.normal(0, 2e-8, chain.n_particles)
    u[5] -= 2 * chain.delta[5]  # contact 6 open
    u[-1] = -2 * chain.delta_wall  # wall spring open
    for mdl in (model, motion.Model("linear", None)):
        diag, off = motion.tangent_stiffness(chain, u, 1e-9, mdl)
        inv_delta, klin_m, sc = compiled.chain_params(chain, mdl)
        kd, ko = np.empty(chain.n_particles), np.empty(chain.n_particles - 1)
        _radau_linear.tangent(u, 1e-9, inv_delta, klin_m, sc, kd, ko)
        assert np.allclose(kd, diag / chain.mass, rtol=1e-12, atol=0)
        assert np.allclose(ko, off / chain.mass, rtol=1e-12, atol=0)
        if mdl.contact == "hertz":  # the open contact and the open wall spring carry no stiffness
            assert off[5] == 0.0 and diag[-1] == pytest.approx(-off[-1], rel=1e-12)


def test_scene_refuses_explicit_on_a_stiff_chain_and_auto_routes_it():
    # a pipeline scene with the stiff wall: dop853-numba is refused before any job (the config
    # check routes the scene as simulate would) and before integrating (it would be held at its
    # stability limit); solver.method: auto routes to the compiled Radau
    import copy

    import pandas as pd
    from wfcopy import SCHEMA, tiny_config

    from granular_wsl.physics.chain import build_chain, chain_table
    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.pipeline.config import ConfigError, resolve_scene, validate_config
    from granular_wsl.pipeline.simulation import run_scene

    cfg = tiny_config()
    cfg["scenes"]["tiny_chirp"]["boundary"] = {"k_wall_N_per_m": 1.0e12}
    cfg["scenes"]["tiny_chirp"]["duration_s"] = cfg["scenes"]["tiny_chirp"]["excitation"]["sweep_s"] = 0.5e-3
    with pytest.raises(ConfigError, match=r"solver.method \(scene 'tiny_chirp'\): .*'auto'"):
        validate_config(copy.deepcopy(cfg), SCHEMA)
    cfg["scenes"]["tiny_chirp"]["solver"]["method"] = "auto"
    cfg = validate_config(cfg, SCHEMA)
    scene = resolve_scene(cfg, "tiny_chirp")
    scene["solver"]["method"] = "dop853-numba"
    chain = build_chain("tiny", cfg["chains"]["tiny"]["angles_deg"], Material.from_config(cfg["material"]),
                        float(cfg["precompression_N"]), Boundary.from_config(scene["boundary"]))
    table = pd.DataFrame(chain_table(chain, "approx"))
    with pytest.raises(integrate.SimulationError, match="'auto'"):
        run_scene(scene, table)
    scene["solver"]["method"] = "auto"
    sim, attrs = run_scene(scene, table)
    assert sim.solver.endswith("radau-numba") and attrs["routing"].startswith("auto: stiff")


def test_work_precision_rows_include_the_stiff_path():
    rows = work_precision.work_precision(paper(), work_precision.WorkPrecisionSettings(
        1e-3, scipy_rtols={}, fast_rtols=[1e-8], symplectic_dts={}, stiff_rtols=[1e-5, 1e-9], repeats=3))
    stiff = {r["rtol"]: r for r in rows if r["method"] == "radau-numba"}
    assert set(stiff) == {1e-5, 1e-9} and all(r["problem"] == "damped" for r in stiff.values())
    # converges towards the (DOP853) reference as the tolerance tightens
    assert stiff[1e-9]["error_rel_max"] < 1e-2 * stiff[1e-5]["error_rel_max"]
    assert stiff[1e-9]["error_rel_max"] < 1e-6
    assert set(work_precision.WP_COLUMNS) <= set(rows[0])
