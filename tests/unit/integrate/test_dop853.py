"""The compiled DOP853 path (granular_wsl.integrate.dop853, dop853-numba) against the SciPy reference path and the
package's own formulas (excitations, dynamic Hertz force, right-hand side)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from helpers.drive import zero_crossing_frequency
from helpers.paper import paper_problem

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import compiled, dop853, drive, tableau
from granular_wsl.physics import motion
from granular_wsl.physics.excitation import (
    Chirp,
    GaussianPulse,
    actuator_displacement,
    drive_max_frequency_hz,
    with_amplitude,
)


@pytest.fixture(scope="module")
def paper():
    return paper_problem(duration_s=2e-3)


@pytest.mark.parametrize("exc", [
    Chirp(3e-9, 5e3, 30e3, 2e-3, 0.2e-3),
    Chirp(1e-9, 1e3, 40e3, 1e-3, 0.0),
    GaussianPulse(2e-9, 18e3, 0.82e-3),
    GaussianPulse(2e-9, 11e3, 0.3e-3, delay_s=0.5e-3),
])
def test_compiled_excitation_matches_actuator_displacement(exc):
    # same formulas; the compiled path removes whole cycles before the sine, so the two differ
    # by the rounding of the phase: a few ulp of the largest phase (~200 rad here) times A
    t = np.r_[np.linspace(-1e-4, 3e-3, 4001), 0.0, 0.2e-3, 1.8e-3, 2e-3, 1e-3]
    ref = actuator_displacement(exc, t)
    got = drive.u0_compiled(t, drive.excitation_params(exc))
    assert np.max(np.abs(got - ref)) <= 8 * np.spacing(200.0) * exc.amplitude_m
    assert np.all(got[t > getattr(exc, "sweep_s", np.inf)] == 0.0)


def test_compiled_hertz_force_matches_expm1_log1p_form():
    x = np.r_[-np.logspace(-12, 0, 200), np.logspace(-12, 1, 200), 0.0, -1.0, -1.5, -1e9]
    ref = motion.hertz_dynamic_force(x)
    got = compiled.hertz_g_compiled(x)
    # both forms are cancellation-free: relative agreement to a few ulp even at |x| = 1e-12
    assert np.allclose(got, ref, rtol=8 * np.finfo(float).eps, atol=0.0)
    assert np.all(got[x <= -1.0] == -1.0)  # the clamp is exact: an open contact carries F = 0


def test_compiled_drive_conventions_without_the_formula():
    # the compiled drives measured, not compared with the Python formula they transcribe:
    # the pulse envelope is A/2 at t0 +- FWHM/2 (carrier at +-1 there), the chirp's zero
    # crossings give a linear 5 -> 30 kHz instantaneous frequency
    fwhm, t0, amp = 0.82e-3, 2.0e-3, 3.0e-9
    p = drive.excitation_params(GaussianPulse(amp, 14.5 / fwhm, fwhm, delay_s=t0))
    u = drive.u0_compiled(np.array([t0 - fwhm / 2, t0 + fwhm / 2]), p)
    np.testing.assert_allclose(u, [-amp / 2, amp / 2], rtol=1e-12)
    c = Chirp(1.0, 5e3, 30e3, 20e-3, 0.0)
    t = np.linspace(0.0, c.sweep_s, 4_000_001)
    tm, f = zero_crossing_frequency(drive.u0_compiled(t, drive.excitation_params(c)), t)
    np.testing.assert_allclose(f, 5e3 + 25e3 * tm / c.sweep_s, rtol=1e-4)
    slope, f0 = np.polyfit(tm, f, 1)
    assert f0 == pytest.approx(5e3, rel=1e-5) and f0 + slope * c.sweep_s == pytest.approx(30e3, rel=1e-5)


def test_compiled_series_branch_matches_expm1_log1p():
    # the branch the paper's drives run (|x| <= 0.012): the 11-term binomial series against
    # expm1(1.5 log1p(x)) (numpy, an independent form), to a few ulp of g
    x = np.r_[np.linspace(-0.0499, 0.0499, 20001), -1e-12, 1e-12, 0.0, 0.012, -0.012]
    ref = np.expm1(1.5 * np.log1p(x))
    got = compiled.hertz_g_series_compiled(x)
    assert np.all(np.abs(got - ref) <= 4 * np.spacing(np.abs(ref)) + 1e-300)
    # and the series is not valid far out (the switch at X_SERIES is needed)
    far = compiled.hertz_g_series_compiled(np.array([-0.9]))[0]
    assert abs(far - np.expm1(1.5 * np.log1p(-0.9))) > 1e-6


@pytest.mark.parametrize("scale", [0.02, 0.045])
def test_compiled_rhs_in_the_series_branch_matches_python_rhs(paper, scale):
    # states near the static state (|x| < 0.05 at every contact): the compiled rhs takes its
    # series branch, the Python rhs evaluates expm1(1.5 log1p(x)); forces agree to rounding
    chain, exc, _ = paper
    model = motion.Model("hertz", 12.5e-3)
    rng = np.random.default_rng(7)
    rhs = motion.make_rhs(chain, exc, model)
    n = chain.n_particles
    for t in (0.1e-3, 0.7e-3):
        x = rng.uniform(-scale, scale, n - 1)
        u = np.r_[0.0, -np.cumsum(x * chain.delta)]  # u_j - u_{j+1} = x_j delta_j
        u -= u.mean()
        y = np.r_[u, rng.normal(0, 1e-4, n)]
        xs = (y[:n - 1] - y[1:n]) / chain.delta
        assert np.max(np.abs(xs)) < compiled.X_SERIES
        ref = rhs(t, y)
        got = compiled.rhs_compiled(chain, exc, model, t, y)
        acc = np.abs(ref[n:]).max()
        assert np.all(np.abs(got[n:] - ref[n:]) <= 1e-12 * acc)
        np.testing.assert_array_equal(got[:n], y[n:])
        # the force is Hertzian, not its linearisation: F0 g(x) differs from F0 * 1.5 x by ~x^2
        lin = chain.precompression_N / chain.mass * 1.5 * xs
        g = compiled.hertz_g_series_compiled(xs) * chain.precompression_N / chain.mass
        assert np.max(np.abs(g - lin)) > 1e-3 * np.max(np.abs(lin))


def test_nan_overlap_is_never_an_open_contact():
    got = compiled.hertz_g_compiled(np.array([np.nan, -np.inf]))
    assert math.isnan(got[0]) and got[1] == -1.0


@pytest.mark.parametrize("contact,tau", [("hertz", 12.5e-3), ("hertz", None), ("linear", 12.5e-3)])
def test_compiled_rhs_matches_python_rhs(paper, contact, tau):
    chain, exc, _ = paper
    model = motion.Model(contact, tau)
    rng = np.random.default_rng(1)
    rhs = motion.make_rhs(chain, exc, model)
    for t in (0.1e-3, 0.7e-3, 1.95e-3):
        y = np.r_[rng.normal(0, 5e-7, chain.n_particles), rng.normal(0, 5e-3, chain.n_particles)]
        ref = rhs(t, y)
        got = compiled.rhs_compiled(chain, exc, model, t, y)
        scale = np.r_[np.full(chain.n_particles, np.abs(ref[:chain.n_particles]).max()),
                      np.full(chain.n_particles, np.abs(ref[chain.n_particles:]).max())]
        assert np.all(np.abs(got - ref) <= 1e-13 * scale)


def test_fast_path_takes_scipy_dop853_steps(paper):
    # a literal transcription of SciPy's DOP853: same steps, same states to rounding
    chain, exc, model = paper
    solver_fast = integrate.Solver("dop853-numba", 1e-6, 1e-6)
    solver_ref = integrate.Solver("DOP853", 1e-6, 1e-6)
    a = integrate.simulate(chain, exc, model, solver_fast, 2e-3)
    b = integrate.simulate(chain, exc, model, solver_ref, 2e-3)
    assert a.n_steps == b.n_steps and a.n_rhs == b.n_rhs
    assert errors.rel_velocity_error(a.v, b.v) < 1e-10
    assert np.max(np.abs(a.u - b.u)) < 1e-10 * np.max(np.abs(b.u))
    assert np.max(np.abs(a.f_wall - b.f_wall)) < 1e-10 * np.max(np.abs(b.f_wall))


def test_fast_path_meets_the_asked_tolerance(paper):
    # the error measure at the default tolerance (rtol = atol = 1e-8): <= 1e-6 against
    # the compiled path at 1e-12 (whose own error is ~1e-10, see benchmarks/speed.py)
    chain, exc, model = paper
    ref = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-12, 1e-12), 2e-3)
    run = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-8, 1e-8), 2e-3)
    scipy_run = integrate.simulate(chain, exc, model, integrate.Solver("RK45", 1e-9, 1e-9), 2e-3)
    assert errors.rel_velocity_error(run.v, ref.v) < 1e-6
    # an independent integrator (RK45, other tableau and step sequence) agrees with the reference
    assert errors.rel_velocity_error(scipy_run.v, ref.v) < 1e-6


def test_gaussian_pulse_run_agrees_with_scipy(paper):
    chain, _, model = paper
    exc = GaussianPulse(3e-9, 18e3, 0.3e-3)
    a = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-9, 1e-9), 1.5e-3)
    b = integrate.simulate(chain, exc, model, integrate.Solver("DOP853", 1e-9, 1e-9), 1.5e-3)
    assert errors.rel_velocity_error(a.v, b.v) < 1e-10


def test_linear_model_matches_exact_state_space_response(paper):
    # independent calculation: scipy.signal.lsim of Eq. (5) with damping (first-order hold,
    # error ~ (omega dt)^2 / 12 ~ 2e-3 at 1 us)
    chain, exc, _ = paper
    model = motion.Model("linear", 12.5e-3)
    unit = with_amplitude(exc, 1.0)
    sim = integrate.simulate(chain, unit, model, integrate.Solver("dop853-numba", 1e-10, 1e-10), 2e-3)
    expected = motion.linear_wall_force_per_metre(chain, unit, model, 2e-3)
    assert np.max(np.abs(sim.f_wall)) == pytest.approx(expected, rel=5e-3)


def test_batch_equals_single_chain_runs(paper):
    chain, exc, model = paper
    other = paper_problem(duration_s=1e-3, angles_deg=[90.0, 40.0] * 10)[0]
    chains = [chain, other, chain]
    excs = [exc, exc, with_amplitude(exc, 3 * exc.amplitude_m)]
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8)
    batch = integrate.simulate_batch(chains, excs, model, solver, 1e-3, lanes=1)  # independent steps: bit-equal
    for m in range(3):
        single = integrate.simulate(chains[m], excs[m], model, solver, 1e-3)
        assert np.array_equal(batch.v[m], single.v)
        assert batch.n_steps[m] == single.n_steps


def test_non_finite_drive_raises_instead_of_opening_contacts(paper):
    chain, exc, model = paper
    # refused where it is made: a NaN amplitude never reaches the integrator
    with pytest.raises(ValueError, match="finite"):
        integrate.simulate(chain, with_amplitude(exc, math.nan), model,
                          integrate.Solver("dop853-numba", 1e-8, 1e-8), 1e-3)


def test_invalid_stiffness_is_an_error(paper):
    chain, exc, model = paper
    beta = chain.beta.copy()
    beta[3] = np.nan
    with pytest.raises(ValueError, match="contact 4"):
        integrate.simulate(chain.with_(beta=beta), exc, model, integrate.Solver("dop853-numba"), 1e-3)


def test_unknown_method_names_the_choices(paper):
    chain, exc, model = paper
    with pytest.raises(ValueError, match="dop853-numba"):
        integrate.simulate(chain, exc, model, integrate.Solver("euler"), 1e-3)


def test_generated_stage_code_is_current():
    # _dop853_stages.py is written by tools/dop853_codegen.py from SciPy's tableau; edits to
    # either must be regenerated (python tools/dop853_codegen.py)
    import importlib.util

    path = Path(__file__).resolve().parents[3] / "tools" / "dop853_codegen.py"
    spec = importlib.util.spec_from_file_location("_dop853_codegen", path)
    codegen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(codegen)
    assert codegen.TARGET == Path(dop853.__file__).resolve().with_name("_dop853_stages.py")  # the file this package imports
    assert codegen.TARGET.read_text() == codegen.source()


def test_generated_stage_sums_equal_the_tableau():
    # the fused loops against a plain evaluation of the Butcher tableau (independent of codegen),
    # on the rows of the arrays of L = 3 lanes of N = 7 particles (the stage sums do not care);
    # the generated Python itself (py_func: what the code says, not a compilation for a length no
    # kernel uses; the compiled kernels are checked step by step against SciPy's DOP853)
    from types import SimpleNamespace

    from granular_wsl.integrate import _dop853_stages as compiled_st

    st = SimpleNamespace(**{name: getattr(compiled_st, name) for name in dir(compiled_st) if name.isupper()},
                         **{name: getattr(compiled_st, name).py_func for name in
                            ("row_width", "stage_state", "step_solution", "error_estimates", "dense_coefficients")})

    N, L = 7, 3
    n = 2 * N * L
    width = st.row_width(N, L)
    rng = np.random.default_rng(4)
    K = rng.standard_normal((16, n))
    y, y_new = rng.standard_normal(n), rng.standard_normal(n)
    h = 3e-7
    w = np.zeros(st.N_ROWS * width)
    rows = w.reshape(st.N_ROWS, width)
    k = np.zeros((16, width))
    k[:, :n] = K
    k = k.reshape(-1)
    rows[st.ROW_Y, :n] = y
    for s in list(range(1, 12)) + [13, 14, 15]:
        st.stage_state(s, k, w, h, N, L)
        assert np.allclose(rows[st.ROW_TMP, :n], y + h * (tableau.TABLEAU_A[s, :s] @ K[:s]), rtol=1e-15, atol=1e-22)
    st.step_solution(k, w, h, N, L)
    assert np.allclose(rows[st.ROW_YNEW, :n], y + h * (tableau.TABLEAU_B @ K[:12]), rtol=1e-15, atol=1e-22)
    assert np.array_equal(rows[st.ROW_TMP, :n], rows[st.ROW_YNEW, :n])  # the argument of the FSAL rhs
    st.error_estimates(k, w, N, L)
    assert np.allclose(rows[st.ROW_E5, :n], tableau.TABLEAU_E5 @ K[:13], rtol=1e-13, atol=1e-13)
    assert np.allclose(rows[st.ROW_E3, :n], tableau.TABLEAU_E3 @ K[:13], rtol=1e-13, atol=1e-13)
    rows[st.ROW_YNEW, :n] = y_new  # the interpolant's coefficients (SciPy's DOP853._dense_output_impl)
    st.dense_coefficients(k, w, h, False, N, L)
    dy = y_new - y
    F = rows[st.ROW_F:st.ROW_F + 7, :n]
    np.testing.assert_array_equal(F[0], dy)
    assert np.allclose(F[1], h * K[0] - dy, rtol=1e-15, atol=1e-15)
    assert np.allclose(F[2], 2 * dy - h * (K[12] + K[0]), rtol=1e-15, atol=1e-15)
    # rtol: 12-term sums with coefficients up to 527, against a matrix product's rounding
    assert np.allclose(F[3:], h * (tableau.TABLEAU_D @ K), rtol=1e-12, atol=1e-18)
    with pytest.raises(ValueError, match="stage index"):
        st.stage_state(12, k, w, h, N, L)
    assert st.STAGE_C == tuple(tableau.TABLEAU_C)


def test_compiled_sine_matches_libm():
    import numba

    @numba.njit
    def sines(x):
        out = np.empty(x.size)
        for i in range(x.size):
            out[i] = drive.sin_reduced(x[i])
        return out

    x = np.r_[np.linspace(-np.pi, np.pi, 200_001), -np.pi, np.pi, 0.0, 0.5 * np.pi, -0.5 * np.pi]
    assert np.max(np.abs(sines(x) - np.sin(x))) <= 2.3e-16  # the fold's rounding of pi, ~1 ulp


def test_lock_step_groups_return_chains_in_input_order(paper):
    # lanes > 1 regroups chains by drive frequency and pads the last group; every output row
    # must still be its own chain's solution (checked against single-chain runs)
    chain, exc, model = paper
    excs = [Chirp(exc.amplitude_m * a, 5e3, f, 1e-3, 0.1e-3)
            for a, f in ((1.0, 35e3), (0.5, 20e3), (2.0, 28e3), (1.0, 22e3), (1.5, 33e3))]
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8)
    out = np.full((5, 1001, 2), np.nan)
    res = integrate.simulate_batch([chain] * 5, excs, model, solver, 1e-3, record=[0, 20], lanes=4, out=out)
    assert res.v is out and np.all(np.isfinite(out))
    for m, e in enumerate(excs):
        single = integrate.simulate(chain, e, model, solver, 1e-3)
        assert errors.rel_velocity_error(res.v[m], single.v[:, [0, 20]]) < 1e-6
        assert res.n_steps[m] >= single.n_steps  # a group takes its chains' smallest steps
    order = np.argsort([drive_max_frequency_hz(e) for e in excs], kind="stable")
    assert res.n_steps[order[0]] == res.n_steps[order[3]]  # the first four share a group


def test_batch_refuses_a_wrong_output_buffer(paper):
    chain, exc, model = paper
    with pytest.raises(ValueError, match=r"shape \(2, 1001, 21\)"):
        integrate.simulate_batch([chain] * 2, [exc] * 2, model, integrate.Solver("dop853-numba"), 1e-3,
                            out=np.empty((2, 1001, 20)))


def test_output_buffers_are_written_in_place_and_give_the_same_run(paper):
    # out=(u, v): the kernel writes into the caller's arrays; the run is bit-identical to one
    # with fresh output memory, and a second call into the same arrays gives it again
    chain, exc, model = paper_problem(1e-3)
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8)
    fresh = integrate.simulate(chain, exc, model, solver, 1e-3)
    u, v = np.full_like(fresh.u, np.nan), np.full_like(fresh.v, np.nan)
    for _ in range(2):
        s = integrate.simulate(chain, exc, model, solver, 1e-3, out=(u, v))
        assert s.u is u and s.v is v
        np.testing.assert_array_equal(u, fresh.u)
        np.testing.assert_array_equal(v, fresh.v)
        assert s.n_steps == fresh.n_steps


def test_output_buffers_of_the_wrong_shape_are_refused(paper):
    chain, exc, model = paper_problem(1e-3)
    n_t = 1001
    with pytest.raises(ValueError, match=r"out v must be .* shape \(1001, 21\)"):
        integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba"), 1e-3,
                           out=(np.empty((n_t, 21)), np.empty((n_t, 20))))
    with pytest.raises(ValueError, match="out u must be"):
        integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba"), 1e-3,
                           out=(np.empty((n_t, 21), dtype=np.float32), np.empty((n_t, 21))))
