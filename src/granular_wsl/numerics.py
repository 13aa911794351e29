"""Numerical verification of Eq. (4): errors, energy, a symplectic integrator, stiffness routing,
the work-precision report and the stability suite (issue 3).

* :func:`rel_velocity_error` is the error measure of every report: max |v - v_ref| / max |v_ref|
  over all particles and samples.
* :func:`energy` is the conserved quantity of the undamped, undriven Eq. (4) written relative to
  the static state (the same variables the integrators use, so nothing of size F0 cancels).
* :func:`simulate_symplectic` is a fixed-step Stormer-Verlet (order 2) or Yoshida (order 4)
  integrator for undamped runs: its energy error stays bounded instead of drifting.
* :func:`stiffness_info` / :func:`choose_method` detect stiffness from the linearised spectrum
  (Eq. 5 with damping) and the damping rate against the step an explicit method needs for
  accuracy, and route stiff problems to SciPy's Radau (L-stable implicit) or stop with a message.
* :func:`work_precision` and :func:`stability_suite` build ``results/benchmarks/work_precision.csv``
  and ``results/tables/stability.csv``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray

from . import fast
from .chain import Chain, build_chain
from .dynamics import Model, SCIPY_METHODS, Simulation, SimulationError, Solver, simulate, velocity_scale, wall_force
from .excitation import Chirp, Excitation, GaussianPulse, actuator_displacement, with_amplitude
from .params import Boundary, Material

#: the compiled default path (registered by ``granular_wsl.fast``)
FAST_METHOD = "dop853-numba"
SYMPLECTIC_METHODS: tuple[str, ...] = ("verlet", "yoshida4")

# Stability limits of the explicit DOP853 stability polynomial (computed by
# ``dop853_stability_limits``): real-axis interval [-R_REAL, 0], imaginary-axis [-i R_IMAG, i R_IMAG].
R_REAL_DOP853 = 6.04
R_IMAG_DOP853 = 4.0  # conservative (the polynomial has a tiny unstable sliver near the axis)


# ----------------------------------------------------------------------------------------------
# The paper's problem
# ----------------------------------------------------------------------------------------------
PAPER_HEAD_DEG: tuple[float, ...] = (90.0, 5.0, 90.0, 7.5, 90.0, 15.0)


def paper_angles(n_contacts: int = 20) -> list[float]:
    """Contact angles of the paper's chain (PAPER_NOTES 7): {90,5,90,7.5,90,15}, then 90, 40, ..."""
    if n_contacts < len(PAPER_HEAD_DEG):
        raise ValueError(f"n_contacts must be >= {len(PAPER_HEAD_DEG)}, got {n_contacts!r}")
    tail = [90.0 if i % 2 == 0 else 40.0 for i in range(n_contacts - len(PAPER_HEAD_DEG))]
    return list(PAPER_HEAD_DEG) + tail


PAPER_MATERIAL = Material(density=2187.0, youngs_modulus=7.2e10, poisson_ratio=0.17, radius=9e-3, height=18e-3)
PAPER_BOUNDARY = Boundary(k_actuator=4.2e7, k_wall=1.5e8)


def paper_problem(duration_s: float = 10e-3, n_contacts: int = 20, precompression_N: float = 100.0,
                  damping_tau_s: float | None = 12.5e-3, max_force_N: float = 0.55,
                  material: Material = PAPER_MATERIAL, boundary: Boundary = PAPER_BOUNDARY,
                  angles_deg: Sequence[float] | None = None, sweep_s: float | None = None,
                  ) -> tuple[Chain, Chirp, Model]:
    """(chain, chirp, model) of the paper: 5-30 kHz chirp over ``sweep_s`` (default the whole
    ``duration_s``), amplitude set so the linearised chain transmits ``max_force_N`` (PAPER_NOTES 11)."""
    from .dynamics import linear_wall_force_per_metre

    angles = paper_angles(n_contacts) if angles_deg is None else list(angles_deg)
    chain = build_chain("paper", angles, material, precompression_N, boundary)
    model = Model(contact="hertz", damping_tau_s=damping_tau_s)
    sweep = duration_s if sweep_s is None else sweep_s
    unit = Chirp(amplitude_m=1.0, sweep_s=sweep)
    per_m = linear_wall_force_per_metre(chain, unit, model, sweep)
    return chain, with_amplitude(unit, max_force_N / per_m), model  # type: ignore[return-value]


# ----------------------------------------------------------------------------------------------
# Error measures
# ----------------------------------------------------------------------------------------------
def rel_velocity_error(v: NDArray[np.float64], v_ref: NDArray[np.float64]) -> float:
    """max |v - v_ref| / max |v_ref| over all samples and particles (the issue's error measure)."""
    v = np.asarray(v)
    v_ref = np.asarray(v_ref)
    if v.shape != v_ref.shape:
        raise ValueError(f"velocity arrays differ in shape: {v.shape} vs reference {v_ref.shape}")
    scale = float(np.max(np.abs(v_ref)))
    if not scale > 0:
        raise ValueError("reference velocity is identically zero; relative error undefined")
    return float(np.max(np.abs(v - v_ref)) / scale)


def chain_psd(t: NDArray[np.float64], v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(freq_hz, PSD summed over particles) of a Hann-windowed periodogram of v, (m/s)^2/Hz."""
    from scipy.signal import periodogram

    fs = 1.0 / float(t[1] - t[0])
    f, p = periodogram(v, fs=fs, window="hann", axis=0, detrend=False)
    return f, p.sum(axis=1)


def psd_relative_difference(t: NDArray[np.float64], v: NDArray[np.float64], v_ref: NDArray[np.float64],
                            f_max_hz: float = 40e3) -> float:
    """Relative L2 difference of the chain-summed PSDs below ``f_max_hz`` (averages, for runs
    where gaps open and point-wise agreement is not expected)."""
    f, p = chain_psd(t, v)
    _, q = chain_psd(t, v_ref)
    sel = f <= f_max_hz
    return float(np.linalg.norm(p[sel] - q[sel]) / np.linalg.norm(q[sel]))


def peak_frequencies_hz(t: NDArray[np.float64], v: NDArray[np.float64], n_peaks: int = 8,
                        f_min_hz: float = 3e3, f_max_hz: float = 40e3) -> NDArray[np.float64]:
    """The ``n_peaks`` strongest local maxima of the chain-summed PSD, refined by a parabola
    through log PSD at the three bins around each maximum (sub-bin), Hz, ascending."""
    f, p = chain_psd(t, v)
    lp = np.log(np.maximum(p, np.finfo(float).tiny))
    i = np.arange(1, f.size - 1)
    is_max = (lp[i] > lp[i - 1]) & (lp[i] >= lp[i + 1]) & (f[i] >= f_min_hz) & (f[i] <= f_max_hz)
    idx = i[is_max]
    idx = idx[np.argsort(lp[idx])[::-1][:n_peaks]]
    a, b, c = lp[idx - 1], lp[idx], lp[idx + 1]
    den = a - 2 * b + c
    shift = np.where(den != 0, 0.5 * (a - c) / np.where(den != 0, den, 1.0), 0.0)
    return np.sort(f[idx] + shift * (f[1] - f[0]))


def peak_frequency_error_hz(t: NDArray[np.float64], v: NDArray[np.float64], v_ref: NDArray[np.float64],
                            n_peaks: int = 8) -> float:
    """max |f_k - f_k,ref| over the strongest PSD peaks of the reference (sub-bin estimates), Hz.

    This is the solver's contribution to a picked peak frequency (``wsl_freq_error_hz``)."""
    fr = peak_frequencies_hz(t, v_ref, n_peaks)
    fv = peak_frequencies_hz(t, v, n_peaks=3 * n_peaks)
    if fv.size == 0 or fr.size == 0:
        return math.nan
    return float(np.max(np.min(np.abs(fr[:, None] - fv[None, :]), axis=1)))


# ----------------------------------------------------------------------------------------------
# Energy (undamped, undriven Eq. 4 relative to the static state)
# ----------------------------------------------------------------------------------------------
def _hertz_potential(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """G(x) = int_0^x g = 2/5 ((1+x)_+^{5/2} - 1) - x  (dimensionless), continuous at x = -1."""
    xc = np.maximum(x, -1.0)
    with np.errstate(divide="ignore"):
        G = 0.4 * np.expm1(2.5 * np.log1p(xc)) - xc
    return np.where(x < -1.0, G - (x - xc), G)  # beyond the gap: g = -1, G grows like -x


def _spring_potential(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """int_0^x max(s, -1) ds for the one-sided linear end springs (dimensionless)."""
    return np.where(x >= -1.0, 0.5 * x**2, -0.5 - x)


def energy(chain: Chain, model: Model, u: NDArray[np.float64], v: NDArray[np.float64],
           u0: NDArray[np.float64] | float = 0.0) -> NDArray[np.float64]:
    """Energy H(t) in J of Eq. (4) relative to the static state, one value per sample.

    H = sum m v^2/2 + sum_j F0 delta_j G(x_j) + F0 delta_a S(x_a) + F0 delta_e S(x_e), with
    x_j = (u_j - u_{j+1})/delta_j, x_a = (u0 - u_1)/delta_a, x_e = u_N/delta_e, G the integral
    of the dynamic Hertz force g and S that of the clamped spring force. dH/dt = 0 without
    damping and with the actuator at rest (u0 = const); linear contacts use k x^2/2.
    """
    u = np.atleast_2d(u)
    v = np.atleast_2d(v)
    u0 = np.broadcast_to(np.asarray(u0, float), (u.shape[0],))
    kin = 0.5 * chain.mass * np.sum(v**2, axis=1)
    du = u[:, :-1] - u[:, 1:]
    F0 = chain.precompression_N
    if model.contact == "hertz":
        d = chain.delta
        pot = np.sum(F0 * d * _hertz_potential(du / d), axis=1)
        da, de = chain.delta_actuator, chain.delta_wall
        pot += F0 * da * _spring_potential((u0 - u[:, 0]) / da) + F0 * de * _spring_potential(u[:, -1] / de)
    else:
        pot = 0.5 * np.sum(chain.k * du**2, axis=1)
        pot += 0.5 * chain.k_actuator * (u0 - u[:, 0]) ** 2 + 0.5 * chain.k_wall * u[:, -1] ** 2
    return kin + pot


def energy_drift(sim: Simulation, chain: Chain, model: Model, t_from_s: float) -> float:
    """max |H(t) - H(t_from)| / H(t_from) over t >= t_from (drive off, damping off)."""
    sel = sim.t >= t_from_s - 1e-12
    H = energy(chain, model, sim.u[sel], sim.v[sel], sim.u0[sel])
    return float(np.max(np.abs(H - H[0])) / H[0])


# ----------------------------------------------------------------------------------------------
# Symplectic fixed-step integrator (undamped runs)
# ----------------------------------------------------------------------------------------------
_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))
_YOSHIDA_W0 = -(2.0 ** (1.0 / 3.0)) / (2.0 - 2.0 ** (1.0 / 3.0))


@nb.njit(cache=True, error_model="numpy")
def _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex):
    n = u.size
    for i in range(n):
        y[i] = u[i]
        y[n + i] = 0.0
    fast._rhs(t, y, dy, f, inv_delta, klin_m, sc, ex)
    for i in range(n):
        a[i] = dy[n + i]


@nb.njit(cache=True, error_model="numpy")
def _symplectic_core(inv_delta, klin_m, sc, ex, h, substeps, n_t, coeffs, out_u, out_v):
    """Kick-drift-kick Verlet composed with ``coeffs`` (Yoshida) on a fixed step h."""
    n = inv_delta.size + 1
    u = np.zeros(n)
    v = np.zeros(n)
    a = np.zeros(n)
    y = np.empty(2 * n)
    dy = np.empty(2 * n)
    f = np.empty(n - 1)
    t = 0.0
    _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex)
    n_rhs = 1
    for k in range(n):
        out_u[0, k] = 0.0
        out_v[0, k] = 0.0
    for jg in range(1, n_t):
        for s in range(substeps):
            for c in coeffs:
                hc = c * h
                for i in range(n):
                    v[i] += 0.5 * hc * a[i]
                    u[i] += hc * v[i]
                t += hc
                _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex)
                n_rhs += 1
                for i in range(n):
                    v[i] += 0.5 * hc * a[i]
        t = jg * (h * substeps)  # no drift of the clock
        for i in range(n):
            out_u[jg, i] = u[i]
            out_v[jg, i] = v[i]
            if not math.isfinite(u[i]) or not math.isfinite(v[i]):
                return 1, n_rhs
    return 0, n_rhs


def simulate_symplectic(chain: Chain, exc: Excitation, model: Model, dt_s: float, duration_s: float,
                        dt_sample_s: float = 1e-6, order: int = 4) -> Simulation:
    """Fixed-step symplectic solution of the undamped Eq. (4): Stormer-Verlet (order 2) or its
    Yoshida triple-jump composition (order 4). ``dt_s`` is rounded down so that an integer
    number of steps fits one sampling interval. Raises ValueError for damped models."""
    if model.damping_tau_s is not None:
        raise ValueError("simulate_symplectic is for undamped runs (model.damping_tau_s = None); "
                         f"got damping_tau_s = {model.damping_tau_s!r}. Use dop853-numba for damped runs")
    if order not in (2, 4):
        raise ValueError(f"symplectic order must be 2 (verlet) or 4 (yoshida4), got {order!r}")
    if not (0 < dt_s and math.isfinite(dt_s)):
        raise ValueError(f"symplectic dt_s must be positive and finite, got {dt_s!r}")
    substeps = max(1, int(math.ceil(dt_sample_s / dt_s - 1e-9)))
    h = dt_sample_s / substeps
    n_t = int(round(duration_s / dt_sample_s)) + 1
    t_grid = np.arange(n_t) * dt_sample_s
    inv_delta, klin_m, sc = fast.chain_params(chain, model)
    coeffs = np.array([1.0]) if order == 2 else np.array([_YOSHIDA_W1, _YOSHIDA_W0, _YOSHIDA_W1])
    n = chain.n_particles
    out_u = np.zeros((n_t, n))
    out_v = np.zeros((n_t, n))
    start = time.perf_counter()
    status, n_rhs = _symplectic_core(inv_delta, klin_m, sc, fast.excitation_params(exc), h, substeps, n_t,
                                     coeffs, out_u, out_v)
    wall = time.perf_counter() - start
    if status != 0:
        raise SimulationError(f"symplectic order {order}: non-finite state with h = {h:.3g} s; reduce dt_s")
    name = "verlet" if order == 2 else "yoshida4"
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=actuator_displacement(exc, t_grid),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=f"granular_wsl.numerics.{name}",
                      rtol=math.nan, atol=math.nan, n_steps=(n_t - 1) * substeps, n_rhs=int(n_rhs),
                      wall_time_s=wall, extra={"dt_s": h})


# ----------------------------------------------------------------------------------------------
# Flop-count lower bound of DOP853 with dense output (README "Numerics")
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy")
def _tp_g(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * fast._g((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy")
def _tp_gs(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * fast._g_series((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy")
def _tp_fma8(y, X, a, reps):
    n = y.size
    for r in range(reps):
        for i in range(n):
            y[i] += (a[0] * X[0, i] + a[1] * X[1, i] + a[2] * X[2, i] + a[3] * X[3, i]
                     + a[4] * X[4, i] + a[5] * X[5, i] + a[6] * X[6, i] + a[7] * X[7, i])
    return y[0]


@nb.njit(cache=True, error_model="numpy")
def _tp_u0(ex, reps):
    s = 0.0
    for r in range(reps):
        s += fast._u0(r * 1e-9, ex)
    return s


_THROUGHPUT: dict[str, float] = {}


def machine_throughput() -> dict[str, float]:
    """Best measured seconds per operation on this machine (vectorised, L1-resident data):
    ``g`` one dynamic Hertz force by the 11-term series (``g_exact``: by sqrt + div), ``fma`` one multiply-add of an
    8-term axpy kernel (register accumulation, one store per 8 FMAs), ``u0`` one chirp value."""
    if _THROUGHPUT:
        return dict(_THROUGHPUT)
    n = 2048
    x = np.linspace(-0.01, 0.01, n)
    out = np.zeros(n)
    y = np.zeros(n)
    X = np.random.default_rng(0).standard_normal((8, n))
    a = np.linspace(0.1, 0.8, 8)
    ex = np.array([0.0, 1e-9, 5e3, 3e4, 1e-2, 2e-4])
    _tp_g(x, out, 1), _tp_gs(x, out, 1), _tp_fma8(y, X, a, 1), _tp_u0(ex, 1)

    def best(fn, *args, per):
        t = []
        for _ in range(7):
            t0 = time.perf_counter()
            fn(*args)
            t.append(time.perf_counter() - t0)
        return min(t) / per

    reps = 2000
    _THROUGHPUT["g_exact"] = best(_tp_g, x, out, reps, per=reps * n)
    _THROUGHPUT["g"] = best(_tp_gs, x, out, reps, per=reps * n)  # the series path the runs take
    _THROUGHPUT["fma"] = best(_tp_fma8, y, X, a, reps, per=reps * n * 8)
    _THROUGHPUT["u0"] = best(_tp_u0, ex, 200_000, per=200_000)
    return dict(_THROUGHPUT)


def dop853_op_counts(n_particles: int, n_attempts: int, n_dense_steps: int, n_grid: int,
                     n_record: int) -> dict[str, float]:
    """Minimum operation counts of DOP853 (SciPy/Hairer tableau) with 7th-order dense output.

    Per attempted step: 12 right-hand sides, each N-1 Hertz forces g, one u0 and ~2N FMAs of
    assembly; the stage sums need nnz(A[1:12]) + nnz(B) = 58 FMAs per state component and
    the error estimate 16 (E5, E3). Per step with grid points: 3 more right-hand sides, 24
    FMAs (A rows 13-15) + 48 (D) + 9 (F0-F2) per component; each grid point costs 7 FMAs per
    recorded component (Horner). Zero coefficients are not counted.
    """
    n = 2 * n_particles
    A = fast._A
    nnz_stage = sum(int(np.count_nonzero(A[s, :s])) for s in range(1, fast.N_STAGES)) + int(np.count_nonzero(fast._B))
    nnz_err = int(np.count_nonzero(fast._E5)) + int(np.count_nonzero(fast._E3))
    nnz_dense = sum(int(np.count_nonzero(A[s, :s])) for s in range(fast.N_STAGES + 1, fast.N_STAGES_EXTENDED))
    nnz_dense += int(np.count_nonzero(fast._D)) + 9
    n_rhs = fast.N_STAGES * n_attempts + 3 * n_dense_steps
    return {
        "g": float(n_rhs * (n_particles - 1)),
        "u0": float(n_rhs),
        "fma": float(n_rhs * 2 * n_particles + n_attempts * (nnz_stage + nnz_err + 1) * n
                     + n_dense_steps * nnz_dense * n + n_grid * 7 * n_record),
        "fma_rhs": float(n_rhs * 2 * n_particles),
        "fma_stages": float(n_attempts * (nnz_stage + nnz_err + 1) * n),
        "fma_dense": float(n_dense_steps * nnz_dense * n + n_grid * 7 * n_record),
    }


def dop853_lower_bound_s(sim: Simulation, n_particles: int, n_record: int) -> dict[str, float]:
    """Lower bound on the run time of ``sim`` (a dop853-numba run): op counts of
    :func:`dop853_op_counts` at its step count times :func:`machine_throughput`, in s."""
    tp = machine_throughput()
    n_attempts = sim.n_steps + int(sim.extra.get("n_rejected", 0))
    n_grid = sim.t.size - 1
    n_dense = min(sim.n_steps, n_grid)
    c = dop853_op_counts(n_particles, n_attempts, n_dense, n_grid, n_record)
    rhs = c["g"] * tp["g"] + c["u0"] * tp["u0"] + c["fma_rhs"] * tp["fma"]
    stages = c["fma_stages"] * tp["fma"]
    dense = c["fma_dense"] * tp["fma"]
    return {"rhs_s": rhs, "stages_s": stages, "dense_s": dense, "total_s": rhs + stages + dense, **tp}
