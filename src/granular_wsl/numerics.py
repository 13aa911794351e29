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
  accuracy, and route stiff problems to the L-stable Radau IIA (``radau-numba``) or stop with a message.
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
from .dynamics import (SCIPY_METHODS, SYMPLECTIC_METHODS, Model, Simulation, SimulationError, Solver, simulate,  # noqa: F401
                       velocity_scale, wall_force)
from .excitation import (Chirp, Excitation, GaussianPulse, actuator_displacement, drive_max_frequency_hz,  # noqa: F401
                         with_amplitude)
from .params import Boundary, Material

#: the compiled default path (registered by ``granular_wsl.fast``)
FAST_METHOD = "dop853-numba"

# Stability limits of the explicit DOP853 stability polynomial (computed by
# ``dop853_stability_limits``): real-axis interval [-R_REAL, 0], imaginary-axis [-i R_IMAG, i R_IMAG].
R_REAL_DOP853 = 6.4
R_IMAG_DOP853 = 5.9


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
@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_g(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * fast._g((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_gs(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * fast._g_series((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_fma8(y, X, a, reps):
    n = y.size
    for r in range(reps):
        for i in range(n):
            y[i] += (a[0] * X[0, i] + a[1] * X[1, i] + a[2] * X[2, i] + a[3] * X[3, i]
                     + a[4] * X[4, i] + a[5] * X[5, i] + a[6] * X[6, i] + a[7] * X[7, i])
    return y[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_u0(ex, reps):
    s = 0.0
    for r in range(reps):
        s += fast._u0(r * 1e-9, ex)
    return s


_THROUGHPUT: dict[str, float] = {}


def machine_throughput() -> dict[str, float]:
    """Best measured seconds per operation on this machine (vectorised, L1-resident data, the
    compiler flags of ``fast``: FMA contraction allowed):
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
            t0 = time.thread_time()  # CPU time of this thread: robust on a shared machine
            fn(*args)
            t.append(time.thread_time() - t0)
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


# ----------------------------------------------------------------------------------------------
# Stiffness detection and routing
# ----------------------------------------------------------------------------------------------
#: an explicit method is "stiff" here when stability, not accuracy, would set its step by more than
#: this factor. Measured: at ratio 9 (k_wall = 1e12 N/m) DOP853's error control holds the step at the
#: stability boundary and the wall mode rings spuriously (10 % velocity error at rtol 1e-8), so the
#: limit is 2, not the textbook 10.
STIFFNESS_RATIO_LIMIT = 2.0
#: DOP853 accuracy step: h * omega ~ C_ACC * rtol^(1/8) (measured on the paper's chain: rtol 1e-8 ->
#: h = 7.7 us at omega_max = 1.33e5 rad/s, i.e. h omega = 1.0)
C_ACC = 10.0
#: stiff problems go to the compiled L-stable Radau IIA (``granular_wsl.radau``); their reference
#: runs use SciPy's ``Radau`` with the Python right-hand side
STIFF_METHOD = "radau-numba"
STIFF_REFERENCE_METHOD = "Radau"


@dataclass(frozen=True)
class StiffnessInfo:
    """Linearised spectrum of Eq. (4)-(6) with damping, against the step DOP853 needs for accuracy."""

    omega_max_rad_s: float  # highest undamped linear eigenfrequency
    damping_rate_per_s: float  # 1/tau (0 undamped)
    lambda_max_abs_per_s: float  # largest |eigenvalue| of the first-order linearised system
    omega_accuracy_rad_s: float  # fastest motion that must be resolved (excited modes / drive)
    h_stability_s: float  # largest stable explicit DOP853 step
    h_accuracy_s: float  # step DOP853 needs for accuracy at rtol
    stiffness_ratio: float  # h_accuracy / h_stability (> STIFFNESS_RATIO_LIMIT: stiff)

    @property
    def stiff(self) -> bool:
        return self.stiffness_ratio > STIFFNESS_RATIO_LIMIT


def stiffness_info(chain: Chain, model: Model, exc: Excitation, rtol: float) -> StiffnessInfo:
    """Stiffness of the problem for an explicit method, from the linearised spectrum (Eq. 5).

    Each linear mode omega_k with damping rate gamma = 1/tau has eigenvalues
    lambda = -gamma/2 +- sqrt(gamma^2/4 - omega_k^2): a damped oscillation (|lambda| = omega_k)
    or, when overdamped, a fast real decay |lambda| ~ gamma. The explicit DOP853 step is stable
    for h |lambda| <= 6.4 on the real axis and 5.97 on the imaginary axis
    (:func:`dop853_stability_limits`). Accuracy needs
    h omega_acc ~ C_ACC rtol^(1/8), with omega_acc the fastest *excited* motion: underdamped
    modes up to 3x the top drive frequency (modes far above the drive band respond only
    quasi-statically, with tiny amplitude) or the drive itself.
    """
    from .linear import eigenmodes

    om = 2 * np.pi * eigenmodes(chain).freq_hz
    gamma = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    disc = gamma**2 / 4 - om**2
    under = disc < 0
    lam_re = np.where(under, -gamma / 2, -gamma / 2 - np.sqrt(np.maximum(disc, 0.0)))
    lam_im = np.where(under, np.sqrt(np.maximum(-disc, 0.0)), 0.0)
    lam_abs = np.hypot(lam_re, lam_im)
    radius = np.where(np.abs(lam_re) >= lam_im, R_REAL_DOP853, R_IMAG_DOP853)
    h_stab = float(np.min(radius / lam_abs))
    w_drive = 2 * np.pi * drive_max_frequency_hz(exc)
    w_modes = om[under & (om <= 3 * w_drive)]
    w_acc = float(max(w_modes.max() if w_modes.size else 0.0, w_drive))
    h_acc = C_ACC * rtol ** (1 / 8) / w_acc
    return StiffnessInfo(omega_max_rad_s=float(om.max()), damping_rate_per_s=gamma,
                         lambda_max_abs_per_s=float(lam_abs.max()), omega_accuracy_rad_s=w_acc,
                         h_stability_s=h_stab, h_accuracy_s=h_acc, stiffness_ratio=h_acc / h_stab)


def choose_method(chain: Chain, model: Model, exc: Excitation, solver: Solver, duration_s: float,
                  max_explicit_steps: float = 5e6, strict: bool = False) -> tuple[str, StiffnessInfo, str]:
    """(method, info, reason): the integrator for this problem.

    ``solver.method == "auto"``: the compiled DOP853 unless the problem is stiff
    (stiffness_ratio > STIFFNESS_RATIO_LIMIT), then the L-stable Radau IIA (``radau-numba``). An
    explicitly requested explicit method is kept on a stiff problem while its stability-limited
    step count stays below ``max_explicit_steps`` (``strict``: not at all, as in the pipeline's
    scenes, where an explicit method held at its stability limit can ring spuriously, see the
    stability suite's stiff-wall case); otherwise SimulationError says what to use instead.
    """
    info = stiffness_info(chain, model, exc, solver.rtol)
    explicit_steps = duration_s / min(info.h_stability_s, info.h_accuracy_s)
    if solver.method == "auto":
        if info.stiff:
            return STIFF_METHOD, info, (f"stiff: stiffness ratio {info.stiffness_ratio:.3g} > {STIFFNESS_RATIO_LIMIT:g} "
                                        f"(|lambda|max = {info.lambda_max_abs_per_s:.3g}/s)")
        return FAST_METHOD, info, f"non-stiff: stiffness ratio {info.stiffness_ratio:.3g}"
    explicit = solver.method in ("RK45", "RK23", "DOP853", FAST_METHOD)
    if explicit and info.stiff and (strict or explicit_steps > max_explicit_steps):
        raise SimulationError(
            f"solver.method = {solver.method!r} is explicit but the problem is stiff (stiffness ratio "
            f"{info.stiffness_ratio:.3g} > {STIFFNESS_RATIO_LIMIT:g}, stable step {info.h_stability_s:.3g} s -> "
            f"~{explicit_steps:.3g} steps). Fix: set solver.method to 'radau-numba' (or 'Radau', or 'auto' "
            "to route automatically)")
    return solver.method, info, "as requested"


#: when Hertz contacts open, the compiled path is re-run at rtol / GAP_REFINEMENT
GAP_REFINEMENT = 100.0


def simulate_auto(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
                  refine_gaps: bool = True) -> tuple[Simulation, StiffnessInfo, str]:
    """``dynamics.simulate`` with the method picked by :func:`choose_method`.

    Gaps: where a Hertz contact opens, [.]_+ makes the right-hand side non-smooth, the error
    estimator no longer sees the local error and loose tolerances lose point-wise accuracy
    (measured: F0 = 1e-3 N at rtol 1e-8 gives 55 % velocity error, at 1e-10 5e-7). With
    ``refine_gaps`` a compiled run in which any contact opened is repeated at
    rtol / GAP_REFINEMENT and that run is returned; the reason says so.
    """
    method, info, reason = choose_method(chain, model, exc, solver, duration_s)
    run_solver = replace(solver, method=method)
    sim = simulate(chain, exc, model, run_solver, duration_s)
    if refine_gaps and method == FAST_METHOD and model.contact == "hertz":
        frac = contacts_open_fraction(chain, sim)
        if frac > 0:
            tight = replace(run_solver, rtol=solver.rtol / GAP_REFINEMENT, atol=solver.atol / GAP_REFINEMENT)
            sim = simulate(chain, exc, model, tight, duration_s)
            reason += (f"; contacts open ({frac:.1%} of contact-samples): re-run at rtol = "
                       f"{tight.rtol:g}")
    return sim, info, reason


def dop853_stability_limits(step: float = 1e-3) -> tuple[float, float]:
    """(real, imaginary) extent of the stability region of DOP853's 12-stage method:
    the first x > 0 with |R(-x)| > 1 and the first y > 0 with |R(iy)| > 1, where
    R(z) = 1 + z b^T (I - z A)^{-1} 1 is the stability function of the tableau."""
    A = fast._A[:fast.N_STAGES, :fast.N_STAGES]
    b = fast._B
    one = np.ones(fast.N_STAGES)

    def R(z: complex) -> complex:
        return 1 + z * b @ np.linalg.solve(np.eye(fast.N_STAGES) - z * A, one)

    grid = np.arange(step, 10.0, step)
    x = next(v for v in grid if abs(R(-v)) > 1)
    y = next(v for v in grid if abs(R(1j * v)) > 1 + 1e-12)
    return float(x), float(y)


# ----------------------------------------------------------------------------------------------
# Work-precision report (results/benchmarks/work_precision.csv)
# ----------------------------------------------------------------------------------------------
WP_COLUMNS = ("method", "problem", "rtol", "dt_s", "error_rel_max", "wsl_freq_error_hz", "wall_s", "cpu_s",
              "n_steps", "n_rhs", "reference", "reference_error_bound", "chosen_default")


def _timed(fn: Callable[[], Simulation], repeats: int) -> tuple[Simulation, float, float]:
    """Run ``fn`` ``repeats`` times: the last result, the median of its own (integrator) wall
    times and the median CPU time of the whole call in this thread (robust on a busy machine)."""
    walls, cpus, sim = [], [], None
    for _ in range(max(1, repeats)):
        c0 = time.thread_time()
        sim = fn()
        cpus.append(time.thread_time() - c0)
        walls.append(sim.wall_time_s)
    return sim, float(np.median(walls)), float(np.median(cpus))  # type: ignore[return-value]


def warm_up() -> None:
    """Compile (or load from the numba cache) every compiled kernel, so that timings exclude it."""
    chain, exc, model = paper_problem(1e-3)
    simulate(chain, exc, model, Solver(FAST_METHOD, 1e-6, 1e-6), 1e-4)
    simulate(chain, exc, model, Solver(STIFF_METHOD, 1e-6, 1e-6), 2e-6)
    simulate_symplectic(chain, exc, replace(model, damping_tau_s=None), 1e-6, 1e-5, order=4)


def work_precision(chain: Chain, exc: Excitation, model: Model, duration_s: float,
                   scipy_rtols: dict[str, Sequence[float]], fast_rtols: Sequence[float],
                   symplectic_dts: dict[str, Sequence[float]], reference_rtol: float = 1e-13,
                   repeats: int = 3, target_error: float = 1e-6, dt_sample_s: float = 1e-6,
                   long_duration_s: float | None = None, stiff_rtols: Sequence[float] = (),
                   log: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:
    """Error against run time for every method (issue 3, Sec. 2), one row per (method, setting).

    Damped problem (``model``): SciPy methods of ``scipy_rtols`` ({method: [rtol, ...]}, Python
    right-hand side), the compiled path at ``fast_rtols`` and the compiled Radau IIA
    (``radau-numba``, the stiff path) at ``stiff_rtols``. Undamped problem (the same with
    damping off): the compiled path and the symplectic methods of ``symplectic_dts``
    ({"verlet"|"yoshida4": [dt_s, ...]}). Each problem's reference is the compiled path at
    ``reference_rtol``; its error bound is its difference to the run at 10x that tolerance.
    ``error_rel_max`` is :func:`rel_velocity_error`; ``wsl_freq_error_hz`` is
    :func:`peak_frequency_error_hz` (shift of the 8 strongest PSD peaks); ``wall_s`` the median
    of ``repeats`` runs of the integrator's own wall time, ``cpu_s`` the median thread CPU time
    of the whole call (robust on a shared machine). ``chosen_default`` marks the loosest compiled tolerance with error
    <= ``target_error`` (the pipeline default). The error grows with simulated time, so with
    ``long_duration_s`` (the pipeline's longest scene) the compiled path alone also runs on
    that longer problem ("damped_long": the chirp sweeps over the whole longer record) and the
    default is chosen there.
    """
    rows: list[dict[str, Any]] = []
    warm_up()
    undamped = replace(model, damping_tau_s=None)
    problems: list[tuple[str, Model, Excitation, float]] = [("damped", model, exc, duration_s),
                                                           ("undamped", undamped, exc, duration_s)]
    if long_duration_s is not None and isinstance(exc, Chirp):
        problems.append(("damped_long", model, replace(exc, sweep_s=long_duration_s), long_duration_s))
    for problem, mdl, exc, duration_s in problems:
        ref = simulate(chain, exc, mdl, Solver(FAST_METHOD, reference_rtol, reference_rtol, dt_sample_s), duration_s)
        ref10 = simulate(chain, exc, mdl, Solver(FAST_METHOD, 10 * reference_rtol, 10 * reference_rtol, dt_sample_s),
                         duration_s)
        bound = rel_velocity_error(ref10.v, ref.v)
        log(f"{problem}: reference {FAST_METHOD} rtol={reference_rtol:g}, error bound {bound:.2e}")

        def add(method: str, rtol: float, dt: float, sim: Simulation, wall: float, cpu: float) -> None:
            rows.append({"method": method, "problem": problem, "rtol": rtol, "dt_s": dt,
                         "error_rel_max": rel_velocity_error(sim.v, ref.v),
                         "wsl_freq_error_hz": peak_frequency_error_hz(sim.t, sim.v, ref.v),
                         "wall_s": wall, "cpu_s": cpu, "n_steps": int(sim.n_steps), "n_rhs": int(sim.n_rhs),
                         "reference": f"{FAST_METHOD} rtol={reference_rtol:g}",
                         "reference_error_bound": bound, "chosen_default": False})
            log(f"  {problem:8s} {method:12s} rtol={rtol:<8.2g} dt={dt:<8.2g} err={rows[-1]['error_rel_max']:.2e} "
                f"wall={wall:.4f}s steps={sim.n_steps}")

        for r in fast_rtols:
            sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(FAST_METHOD, r, r, dt_sample_s),
                                                     duration_s), max(repeats, 5))
            add(FAST_METHOD, r, math.nan, sim, wall, cpu)
        if problem == "damped_long":
            continue
        if problem == "damped":
            for method, rtols in scipy_rtols.items():
                if method not in SCIPY_METHODS:
                    raise ValueError(f"numerics.work_precision.scipy_methods: {method!r} is not one of {SCIPY_METHODS}")
                for r in rtols:
                    sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(method, r, r, dt_sample_s),
                                                             duration_s), repeats)
                    add(f"scipy.{method}", r, math.nan, sim, wall, cpu)
            for r in stiff_rtols:
                sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(STIFF_METHOD, r, r, dt_sample_s),
                                                         duration_s), repeats)
                add(STIFF_METHOD, r, math.nan, sim, wall, cpu)
        else:
            for method, dts in symplectic_dts.items():
                if method not in SYMPLECTIC_METHODS:
                    raise ValueError(f"numerics.work_precision.symplectic: {method!r} is not one of {SYMPLECTIC_METHODS}")
                order = 2 if method == "verlet" else 4
                for dt in dts:
                    sim, wall, cpu = _timed(lambda: simulate_symplectic(chain, exc, mdl, dt, duration_s, dt_sample_s,
                                                                        order), repeats)
                    add(method, math.nan, float(sim.extra["dt_s"]), sim, wall, cpu)
    judge = "damped_long" if any(r["problem"] == "damped_long" for r in rows) else "damped"
    fast_damped = [row for row in rows if row["method"] == FAST_METHOD and row["problem"] == judge
                   and row["error_rel_max"] <= target_error]
    if fast_damped:
        max(fast_damped, key=lambda row: row["rtol"])["chosen_default"] = True
    return rows


def default_tolerance(rows: Sequence[dict[str, Any]]) -> float:
    """The compiled path's rtol marked ``chosen_default`` in a work-precision table."""
    chosen = [float(r["rtol"]) for r in rows if str(r["chosen_default"]).lower() in ("true", "1")]
    if not chosen:
        raise ValueError("work-precision table has no row with chosen_default = True: no compiled "
                         "tolerance met the target error; tighten numerics.work_precision.fast_rtols")
    return chosen[0]


def solver_error_hz(rows: Sequence[dict[str, Any]], method: str, rtol: float, problem: str | None = None) -> float:
    """Solver contribution to a WSL peak frequency (Hz) for a run with ``method`` at ``rtol``.

    Read from the work-precision table (``wsl_freq_error_hz``, rows as dicts, e.g.
    ``io.read_csv(path).to_dict("records")``): the value at the tightest listed rtol that is
    >= ``rtol`` (conservative: a looser tolerance has the larger error). ``problem`` defaults to
    "damped_long" (40 ms, like the pipeline's chirp scenes) where the table has it for the
    method, else "damped". Method names may carry the ``scipy.`` or ``granular_wsl.fast.``
    prefix of ``Simulation.solver``. Raises ValueError if the table has no row for the method
    or ``rtol`` is looser than every listed one.
    """
    base = method.removeprefix("granular_wsl.fast.").removeprefix("scipy.")
    names = {method, base, f"scipy.{base}"}
    if problem is None:
        problem = "damped_long" if any(r["method"] in names and r["problem"] == "damped_long" for r in rows) else "damped"
    cand = [r for r in rows if r["method"] in names and r["problem"] == problem and float(r["rtol"]) >= rtol * (1 - 1e-9)]
    if not cand:
        have = sorted({(r["method"], float(r["rtol"])) for r in rows if r["problem"] == problem}, key=str)
        raise ValueError(f"solver_error_hz: no work-precision row for method {method!r} with rtol >= {rtol:g}; "
                         f"table has {have}. Fix: add the tolerance to numerics.work_precision")
    return float(min(cand, key=lambda r: float(r["rtol"]))["wsl_freq_error_hz"])


# ----------------------------------------------------------------------------------------------
# Stability suite (results/tables/stability.csv)
# ----------------------------------------------------------------------------------------------
STABILITY_COLUMNS = ("case", "description", "method", "routing", "stiffness_ratio", "rtol", "n_steps",
                     "wall_s", "error_metric", "error", "reference", "energy_drift", "contacts_open_fraction",
                     "criterion", "passed", "note")


def contacts_open_fraction(chain: Chain, sim: Simulation) -> float:
    """Fraction of (sample, contact) pairs with an open Hertz contact, x_j <= -1 (NaN excluded)."""
    x = (sim.u[:, :-1] - sim.u[:, 1:]) / chain.delta
    return float(np.mean(x <= -1.0))


def stability_suite(duration_s: float = 2e-3, undamped_duration_s: float = 50e-3,
                    undamped_sweep_s: float = 5e-3, rtol: float = 1e-8, reference_rtol: float = 1e-12,
                    error_limit: float = 1e-5, psd_limit: float = 1e-2, drift_limit: float = 1e-6,
                    stiff_duration_s: float = 0.5e-3, stiff_reference_rtol: float = 1e-10,
                    stiff_error_limit: float = 1e-3,
                    log: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:
    """Stiff and extreme cases of Eq. (4) (issue 3, Sec. 3): one row per case.

    Every case runs through :func:`choose_method` with ``method = "auto"`` at ``rtol`` and is
    compared with a reference (the compiled DOP853 at ``reference_rtol`` unless stated). Where
    contacts open, the right-hand side loses smoothness and point-wise agreement is not
    expected of any method (a gap opening shifted by one step shifts everything after it):
    those cases are judged on the chain-summed PSD (:func:`psd_relative_difference`) and the
    point-wise error is only reported.
    """
    rows: list[dict[str, Any]] = []
    base_chain, base_exc, model = paper_problem(duration_s)
    auto = Solver("auto", rtol, rtol)
    warm_up()

    def reference(chain: Chain, exc: Excitation, mdl: Model, T: float, r: float = reference_rtol) -> Simulation:
        return simulate(chain, exc, mdl, Solver(FAST_METHOD, r, r), T)

    def case(name: str, description: str, chain: Chain, exc: Excitation, mdl: Model, T: float = duration_s,
             gaps: bool = False, energy_from: float | None = None, ref_rtol: float = reference_rtol,
             extra_check: Callable[[Simulation], tuple[bool, str]] | None = None, stiff: bool = False) -> None:
        log(f"case {name}")
        sim, info, reason = simulate_auto(chain, exc, mdl, auto, T)
        if stiff:  # stiff: the reference is SciPy's Radau (Python rhs) at a tight tolerance
            ref = simulate(chain, exc, mdl, Solver(STIFF_REFERENCE_METHOD, stiff_reference_rtol, stiff_reference_rtol), T)
            ref_name = f"scipy.{STIFF_REFERENCE_METHOD} rtol={stiff_reference_rtol:g}"
            limit = stiff_error_limit
        else:
            ref = reference(chain, exc, mdl, T, ref_rtol)
            ref_name = f"{FAST_METHOD} rtol={ref_rtol:g}"
            limit = error_limit
        err = rel_velocity_error(sim.v, ref.v)
        row: dict[str, Any] = {"case": name, "description": description, "method": sim.solver, "routing": reason,
                               "stiffness_ratio": info.stiffness_ratio, "rtol": sim.rtol, "n_steps": sim.n_steps,
                               "wall_s": sim.wall_time_s, "reference": ref_name,
                               "energy_drift": math.nan, "contacts_open_fraction": contacts_open_fraction(chain, ref),
                               "note": ""}
        ok = True
        if gaps:
            perr = psd_relative_difference(sim.t, sim.v, ref.v)
            row.update(error_metric="psd_rel_l2", error=perr,
                       criterion=f"contacts open: chain-summed PSD rel. L2 difference <= {psd_limit:g} "
                                 f"(point-wise error {err:.2e} reported, not judged)")
            ok = perr <= psd_limit
        else:
            row.update(error_metric="rel_velocity_error", error=err,
                       criterion=f"max|v - v_ref|/max|v_ref| <= {limit:g}"
                                 + (" (stiff: must be routed to the L-stable Radau IIA; loose limit because"
                                    " atol, relative to A omega_max, dominates the small velocities)" if stiff else ""))
            ok = err <= limit
        if energy_from is not None:
            drift = energy_drift(sim, chain, mdl, energy_from)
            row["energy_drift"] = drift
            row["criterion"] += f"; energy drift after the drive <= {drift_limit:g}"
            ok = ok and drift <= drift_limit
        if extra_check is not None:
            ok2, note = extra_check(sim)
            row["note"] = note
            row["criterion"] += "; " + note.split(":")[0]
            ok = ok and ok2
        row["passed"] = bool(ok)
        rows.append(row)

    case("paper", "control: the paper's chain, F0 = 100 N, tau = 12.5 ms, 0.55 N chirp", base_chain, base_exc, model)
    short_chain, short_exc, _ = paper_problem(stiff_duration_s)
    case("tau_1e-8", "stiff damping tau = 1e-8 s (overdamped, |lambda| ~ 1e8/s)", short_chain, short_exc,
         Model("hertz", 1e-8), T=stiff_duration_s, stiff=True)
    case("k_wall_1e12", "stiff wall spring k_e = 1e12 N/m (wall mode ~1.6 MHz)", short_chain.with_(k_wall=1e12),
         short_exc, model, T=stiff_duration_s, stiff=True)
    ang = paper_angles(20)
    ang[1] = 0.5
    case("angle_0.5deg", "contact 2 at 0.5 deg (near line contact: large beta)",
         build_chain("paper", ang, PAPER_MATERIAL, 100.0, PAPER_BOUNDARY), base_exc, model)
    ang90 = [90.0] * 20
    ang8999 = [89.99] * 20
    chain90 = build_chain("all90", ang90, PAPER_MATERIAL, 100.0, PAPER_BOUNDARY)
    chain8999 = build_chain("all89.99", ang8999, PAPER_MATERIAL, 100.0, PAPER_BOUNDARY)
    run90 = reference(chain90, base_exc, model, duration_s)

    def continuity(sim: Simulation) -> tuple[bool, str]:
        d = rel_velocity_error(sim.v, run90.v)
        dbeta = float(abs(chain8999.beta[0] / chain90.beta[0] - 1))
        return d <= 10 * dbeta + 1e-6, (f"continuity at 90 deg: |v(89.99) - v(90)|/max|v| = {d:.2e} <= "
                                       f"10 |beta(89.99)/beta(90) - 1| + 1e-6 = {10 * dbeta + 1e-6:.2e}")

    case("angle_89.99deg", "every contact at 89.99 deg (Eq. 2 near its 0/0 point)", chain8999, base_exc, model,
         extra_check=continuity)
    case("angle_90deg", "every contact at exactly 90 deg (Hertz sphere limit)", chain90, base_exc, model)
    weak = base_chain.with_(precompression_N=1e-3)
    case("F0_1e-3N", "weak precompression F0 = 1e-3 N with the paper's drive amplitude: contacts open",
         weak, base_exc, model, gaps=True)
    big = with_amplitude(base_exc, 1000 * base_exc.amplitude_m)
    case("large_drive", "drive amplitude x1000 (4.9 um > static overlaps): Hertz contacts open", base_chain, big,
         model, gaps=True)
    # undamped, 50 ms: chirp over the first part, then free ringing (energy must stay constant)
    und_chain, und_exc, _ = paper_problem(undamped_sweep_s)
    case("undamped_50ms", f"no damping, chirp {undamped_sweep_s * 1e3:g} ms then free to "
         f"{undamped_duration_s * 1e3:g} ms: energy drift", und_chain, und_exc, Model("hertz", None),
         T=undamped_duration_s, energy_from=undamped_sweep_s)
    # the symplectic method on the same undamped run
    log("case undamped_50ms_yoshida4")
    und = Model("hertz", None)
    ys = simulate_symplectic(und_chain, und_exc, und, 0.25e-6, undamped_duration_s, order=4)
    yref = reference(und_chain, und_exc, und, undamped_duration_s)
    drift = energy_drift(ys, und_chain, und, undamped_sweep_s)
    yerr = rel_velocity_error(ys.v, yref.v)
    rows.append({"case": "undamped_50ms_yoshida4", "description": "same run, fixed-step symplectic Yoshida (order 4), "
                 "h = 0.25 us", "method": ys.solver, "routing": "requested (symplectic, undamped)",
                 "stiffness_ratio": math.nan, "rtol": math.nan, "n_steps": ys.n_steps, "wall_s": ys.wall_time_s,
                 "error_metric": "rel_velocity_error", "error": yerr, "reference": f"{FAST_METHOD} rtol={reference_rtol:g}",
                 "energy_drift": drift, "contacts_open_fraction": 0.0,
                 "criterion": f"energy drift after the drive <= {drift_limit:g} (bounded, no secular growth); "
                              f"error <= 1e-3", "passed": bool(drift <= drift_limit and yerr <= 1e-3), "note": ""})
    # a NaN stiffness must be an error, never an open contact
    log("case nan_stiffness")
    beta = base_chain.beta.copy()
    beta[4] = np.nan
    try:
        simulate_auto(base_chain.with_(beta=beta), base_exc, model, auto, duration_s)
        passed, note = False, "no error raised"
    except (ValueError, SimulationError) as err:
        passed, note = "contact 5" in str(err), str(err)[:160]
    rows.append({"case": "nan_stiffness", "description": "beta of contact 5 = NaN", "method": "-", "routing": "-",
                 "stiffness_ratio": math.nan, "rtol": rtol, "n_steps": 0, "wall_s": 0.0, "error_metric": "-",
                 "error": math.nan, "reference": "-", "energy_drift": math.nan, "contacts_open_fraction": math.nan,
                 "criterion": "refused with an error naming the contact (never read as an open contact)",
                 "passed": passed, "note": note})
    return rows


def work_precision_figure(rows: Sequence[dict[str, Any]]) -> Any:
    """Log-log error (max relative velocity error) against median CPU time per run, one line
    per method and problem; the chosen default is ringed."""
    from . import plotting as pl

    fig, ax = pl.figure(width="double", aspect=0.5)
    keys = sorted({(r["problem"], r["method"]) for r in rows})
    markers = {"damped": "o", "undamped": "s", "damped_long": "^"}
    for problem, method in keys:
        sel = [r for r in rows if r["problem"] == problem and r["method"] == method]
        sel.sort(key=lambda r: float(r["cpu_s"]))
        ax.loglog([float(r["cpu_s"]) for r in sel], [float(r["error_rel_max"]) for r in sel],
                  marker=markers.get(problem, "o"), ms=3.5, lw=1.0,
                  label=f"{method} ({PROBLEM_LABELS.get(problem, problem)})")
        for r in sel:
            if str(r["chosen_default"]).lower() in ("true", "1"):
                ax.loglog([float(r["cpu_s"])], [float(r["error_rel_max"])], "o", ms=10, mfc="none", mec="k",
                          label=f"pipeline default rtol = {float(r['rtol']):g}")
    ax.set_xlabel("CPU time per run (s, median of the calling thread)")
    ax.set_ylabel("max |v - v_ref| / max |v_ref| (1)")
    ax.grid(True, which="major", lw=0.3)
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return fig


#: legend names of the work-precision problems (rows' ``problem``)
PROBLEM_LABELS = {"damped": "short chirp, damped", "undamped": "short chirp, undamped",
                  "damped_long": "40 ms, damped"}


def save_figure(fig: Any, paths: Sequence[str], provenance: dict[str, str], title: str) -> None:
    """Save through the project's one figure style (``plotting.save``)."""
    from . import plotting as pl

    pl.save(fig, paths, provenance, title)
