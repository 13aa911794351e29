"""Compiled integrator for Eq. (4) with the boundary equations (6a)/(6b): DOP853 in numba.

This is the fast path behind ``dynamics.simulate(..., Solver(method="dop853-numba"))`` and the
batch path :func:`simulate_batch` (M chains in one call: groups of L chains in lock step,
``numba.prange`` over the groups); ``radau-numba`` (the stiff path) lives in ``radau``.

Layout. One kernel, :func:`_dop853`, integrates L chains at once on flat lane-major arrays
(index i*L + l: state component i of chain l); L = 1 is the single-chain path. The stage sums,
the solution, the error estimates and the dense-output coefficients are the fused loops of the
generated module ``_dop853_stages`` (``dop853_codegen``: SciPy's tableau as literals).

Algorithm. Dormand-Prince 8(5,3) with Hairer's 7th-order dense output, a transcription
of SciPy's ``DOP853`` (same Butcher tableau, imported from SciPy; same error norm
``|h| e5^2 / sqrt((e5^2 + 0.01 e3^2) n)``, same step-size control SAFETY = 0.9,
factor in [0.2, 10], same initial-step selection). Given the same right-hand side the two
paths therefore take the same steps; ``tests/test_fast.py`` checks step counts and states
against the SciPy reference path. Tolerances follow ``dynamics.Solver``: atol is relative to the
drive amplitude A on displacements and to A*omega_max on velocities.

Right-hand side. As in ``dynamics.make_rhs`` the forces are written relative to the static
state, f_j = F_j - F0 = F0 g(x_j), x_j = (u_j - u_{j+1})/delta_j, so nothing of size F0
cancels. ``dynamics.hertz_dynamic_force`` evaluates g(x) = (1+x)_+^{3/2} - 1 as
expm1(1.5 log1p(max(x, -1))); here we use the algebraically identical, cancellation-free

    s = sqrt(1 + x_c),  g = x_c (2 + x_c + s) / (1 + s),     x_c = max(x, -1)

(from s^3 - 1 = (s - 1)(s^2 + s + 1) and s - 1 = x_c/(1 + s)), one square root and one division
instead of a log and an exp, which LLVM vectorises; and when every contact of the chain is within
|x| < 0.05 of the static state (the paper's drives: |x| <= 0.012), the binomial series of g to 11
terms (Horner, no sqrt or division; truncation < 3.3e-18 relative). All three forms agree to
3 ulp (tested). The clamp
is exact: x <= -1 gives s = 0 and g = -1 (the contact carries no force, F_j = 0). The clamp is
written ``if x < -1: x = -1``, which leaves NaN untouched, so a NaN overlap is never read as an
open contact; any non-finite state stops the run with ``SimulationError``.

Excitations. ``Chirp`` and ``GaussianPulse`` of ``excitation.py`` are re-implemented inside
numba with the same formulas, coded as a parameter vector (see :func:`excitation_params`), the
sine by a branch-free polynomial so that the lanes' sines vectorise (:func:`_sin_reduced`);
``tests/test_fast.py`` checks them against ``excitation.actuator_displacement``.

Floating point. Every kernel is compiled with ``fastmath={"contract"}`` only: LLVM may fuse a
multiply and an add into one FMA (one rounding instead of two, ~10 % faster), nothing else (no
reassociation, no assumption that values are finite, so NaN checks keep working). The results
differ from SciPy's by that rounding; the steps taken are still SciPy's (tested).

Compile cost. Everything is ``cache=True``: the first call in a fresh environment compiles
(cold), later processes load the cache from ``__pycache__`` (warm).
``benchmarks/compile_cost.py`` prints both. numba checks a cached function against its own file
only; the package drops its whole numba cache when any of its code changes (``__init__.py``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray
from scipy.integrate._ivp import dop853_coefficients as _dop

from .chain import Chain
from .dynamics import Model, Simulation, SimulationError, Solver, velocity_scale, wall_force
from .excitation import Chirp, Excitation, GaussianPulse, drive_max_frequency_hz
from ._dop853_stages import dense_coefficients, error_estimates, stage_state, step_solution

#: methods served by this module (``dynamics.simulate`` dispatches every non-SciPy name here):
#: the compiled DOP853, and the compiled L-stable Radau IIA of ``granular_wsl.radau`` (the stiff
#: path; SciPy's ``Radau`` with the Python rhs is its reference)
FAST_METHODS: tuple[str, ...] = ("dop853-numba", "radau-numba")

# Butcher tableau of DOP853 (SciPy's copy of Hairer's coefficients), contiguous float64.
_A = np.ascontiguousarray(_dop.A, dtype=np.float64)  # (16, 16)
_B = np.ascontiguousarray(_dop.B, dtype=np.float64)  # (12,)
_C = np.ascontiguousarray(_dop.C, dtype=np.float64)  # (16,)
_E3 = np.ascontiguousarray(_dop.E3, dtype=np.float64)  # (13,)
_E5 = np.ascontiguousarray(_dop.E5, dtype=np.float64)  # (13,)
_D = np.ascontiguousarray(_dop.D, dtype=np.float64)  # (4, 16)
N_STAGES = 12
N_STAGES_EXTENDED = 16

# Layout of the scalar parameter vector of one chain.
_P_F0M, _P_INVDA, _P_INVDE, _P_KAM, _P_KEM, _P_DAMP, _P_HERTZ = range(7)
N_SCALARS = 7
# Layout of the excitation vector: kind (0 chirp, 1 gmsp), A, then per kind
#   chirp: f_start, f_end, T, taper      gmsp: f_c, fwhm, t0, (unused)
N_EXC = 6

# Status codes of the integrator core.
OK, TOO_SMALL_STEP, NON_FINITE, MAX_STEPS = 0, 1, 2, 3
_STATUS_TEXT = {TOO_SMALL_STEP: "step size fell below 10 ulp of t (stiff or singular problem)",
                NON_FINITE: "non-finite state (NaN/inf): check the chain's stiffnesses and the drive",
                MAX_STEPS: "exceeded max_steps"}


# ----------------------------------------------------------------------------------------------
# Excitation and right-hand side (compiled)
# ----------------------------------------------------------------------------------------------
#: Taylor coefficients (-1)^k / (2k+1)! of sin x / x in x^2, k = 1..10 (remainder on
#: |x| <= pi/2 below (pi/2)^22 / 23! = 1.2e-18)
_SIN_TAYLOR = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(1, 11))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _sin_reduced(x: float) -> float:
    """sin(x) for |x| <= pi, branch-free so that loops over chains vectorise (libm's sine does
    not): folded to |x| <= pi/2 by sin(pi - x) = sin(x), then the Taylor polynomial to x^21.
    Within 2e-16 of libm's sine (the fold's rounding of pi; tested)."""
    if x > 0.5 * np.pi:
        x = np.pi - x
    elif x < -0.5 * np.pi:
        x = -np.pi - x
    x2 = x * x
    p = _SIN_TAYLOR[9]
    p = _SIN_TAYLOR[8] + x2 * p
    p = _SIN_TAYLOR[7] + x2 * p
    p = _SIN_TAYLOR[6] + x2 * p
    p = _SIN_TAYLOR[5] + x2 * p
    p = _SIN_TAYLOR[4] + x2 * p
    p = _SIN_TAYLOR[3] + x2 * p
    p = _SIN_TAYLOR[2] + x2 * p
    p = _SIN_TAYLOR[1] + x2 * p
    p = _SIN_TAYLOR[0] + x2 * p
    return x + x * (x2 * p)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # not inlined: inlining its branches slows _rhs 2x
def _u0_parts(t: float, ex: NDArray[np.float64]) -> tuple[float, float]:
    """(amplitude, phase) with u0(t) = amplitude * sin(phase), phase in [-pi, pi].

    Same formulas as ``excitation.actuator_displacement``, except that whole cycles are removed
    from the phase before the sine; u0 then differs from NumPy's by the rounding of the phase
    itself, a few ulp of 2 pi f t (tested).
    """
    A = ex[1]
    if ex[0] == 0.0:  # chirp
        f1 = ex[2]
        f2 = ex[3]
        T = ex[4]
        r = ex[5]
        if t < 0.0 or t > T:
            return 0.0, 0.0
        cycles = f1 * t + (f2 - f1) * t**2 / (2 * T)
        w = 1.0
        if r > 0.0:
            if t < r:
                w = np.sin(np.pi * t / (2 * r)) ** 2
            if t > T - r:
                w = np.sin(np.pi * (T - t) / (2 * r)) ** 2
        return A * w, 2 * np.pi * (cycles - np.floor(cycles + 0.5))
    # Gaussian-modulated sine
    fc = ex[2]
    fwhm = ex[3]
    s = t - ex[4]
    env = np.exp(-4 * math.log(2.0) * s**2 / fwhm**2)
    cycles = fc * s
    return A * env, 2 * np.pi * (cycles - np.floor(cycles + 0.5))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _u0(t: float, ex: NDArray[np.float64]) -> float:
    """Actuator displacement u0(t) (Eqs. of ``excitation``; see ``_u0_parts``)."""
    amp, phase = _u0_parts(t, ex)
    return amp * _sin_reduced(phase)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def u0_compiled(t: NDArray[np.float64], ex: NDArray[np.float64]) -> NDArray[np.float64]:
    """Compiled u0(t) on an array of times: the drive as the kernel sees it (``Simulation.u0`` of
    the compiled path; tested against ``excitation.actuator_displacement``)."""
    out = np.empty(t.size)
    phase = np.empty(t.size)
    for i in range(t.size):
        out[i], phase[i] = _u0_parts(t[i], ex)
    for i in range(t.size):  # the sines at once (vectorises)
        out[i] = out[i] * _sin_reduced(phase[i])
    return out


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _g(x: float) -> float:
    """(1 + x)_+^{3/2} - 1, cancellation-free; NaN stays NaN (a NaN is never an open contact)."""
    if x < -1.0:
        x = -1.0
    s = np.sqrt(1.0 + x)
    return x * (2.0 + x + s) / (1.0 + s)


#: below this |x| the binomial series of g is used (remainder < 3.3e-18 relative, see _g_series)
X_SERIES = 0.05


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _g_series(x: float) -> float:
    """g(x) = sum_{k=1}^{11} C(3/2, k) x^k for |x| < X_SERIES (Horner, 11 multiply-adds, no sqrt/div).

    For k >= 2 the binomial terms alternate in sign and shrink, so the truncation error is below
    the first omitted term, |C(3/2, 12)| |x|^12 <= 3.3e-18 |g(x)| at |x| = 0.05: the sum equals g
    to rounding (tested against expm1(1.5 log1p(x)) to 2 ulp).
    The coefficients (odd integers over powers of two) are exact in binary.
    """
    p = -0.0012645721435546875
    p = 0.001636505126953125 + x * p
    p = -0.0021820068359375 + x * p
    p = 0.003021240234375 + x * p
    p = -0.00439453125 + x * p
    p = 0.0068359375 + x * p
    p = -0.01171875 + x * p
    p = 0.0234375 + x * p
    p = -0.0625 + x * p
    p = 0.375 + x * p
    p = 1.5 + x * p
    return x * p


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def hertz_g_series_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled series form of g (tests; valid for |x| < X_SERIES)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = _g_series(x[i])
    return out


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def hertz_g_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled g(x) (for tests against ``dynamics.hertz_dynamic_force``)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = _g(x[i])
    return out


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _rhs(t: float, y: NDArray[np.float64], dy: NDArray[np.float64], f: NDArray[np.float64],
         inv_delta: NDArray[np.float64], klin_m: NDArray[np.float64], sc: NDArray[np.float64],
         ex: NDArray[np.float64]) -> None:
    """dy = F(t, y) for y = [u_1..u_N, v_1..v_N]; ``f`` is scratch of length N-1 (dynamic forces / m)."""
    n = y.size // 2
    nc = n - 1
    F0m = sc[_P_F0M]
    damp = sc[_P_DAMP]
    u0 = _u0(t, ex)
    if sc[_P_HERTZ] != 0.0:
        # series form unless some contact is far from the static state (see _rhs_lanes)
        n_far = 0
        for j in range(nc):
            x = (y[j] - y[j + 1]) * inv_delta[j]
            n_far += abs(x) >= X_SERIES
            f[j] = F0m * _g_series(x)
        if n_far > 0:
            for j in range(nc):
                f[j] = F0m * _g((y[j] - y[j + 1]) * inv_delta[j])
        xa = (u0 - y[0]) * sc[_P_INVDA]
        if xa < -1.0:
            xa = -1.0
        xe = y[nc] * sc[_P_INVDE]
        if xe < -1.0:
            xe = -1.0
        fa = F0m * xa
        fe = F0m * xe
    else:
        for j in range(nc):
            f[j] = klin_m[j] * (y[j] - y[j + 1])
        fa = sc[_P_KAM] * (u0 - y[0])
        fe = sc[_P_KEM] * y[nc]
    for i in range(n):
        dy[i] = y[n + i]
    dy[n] = fa - f[0] - damp * y[n]
    for i in range(1, nc):
        dy[n + i] = f[i - 1] - f[i] - damp * y[n + i]
    dy[n + nc] = f[nc - 1] - fe - damp * y[n + nc]


# ----------------------------------------------------------------------------------------------
# Right-hand side of L chains at once (lock-step lanes: loops over the chains vectorise)
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _rhs_lanes(t, y, dy, f, fa, fe, inv_delta, klin_m, sc, ex, L):
    """Right-hand side of L chains at once; arrays are flat, index i*L + l (component i, lane l).

    Same arithmetic as ``_rhs`` lane by lane (the series/exact switch is taken per group)."""
    n = y.size // L // 2
    nc = n - 1
    hertz = sc[_P_HERTZ * L] != 0.0
    for l in range(L):  # drive amplitude and phase per chain (branches), into fa/fe as scratch
        fa[l], fe[l] = _u0_parts(t, ex[l])
    for l in range(L):  # the sines of all chains at once (vectorises)
        fa[l] = fa[l] * _sin_reduced(fe[l])
    for l in range(L):
        u0 = fa[l]
        if hertz:
            xa = (u0 - y[l]) * sc[_P_INVDA * L + l]
            if xa < -1.0:
                xa = -1.0
            xe = y[nc * L + l] * sc[_P_INVDE * L + l]
            if xe < -1.0:
                xe = -1.0
            fa[l] = sc[_P_F0M * L + l] * xa
            fe[l] = sc[_P_F0M * L + l] * xe
        else:
            fa[l] = sc[_P_KAM * L + l] * (u0 - y[l])
            fe[l] = sc[_P_KEM * L + l] * y[nc * L + l]
    if hertz:
        # series form unless some contact is far from the static state (then the exact form
        # for the whole group), in one pass: the count of far contacts vectorises, a max does not
        n_far = 0
        for j in range(nc):
            for l in range(L):
                q = j * L + l
                x = (y[q] - y[q + L]) * inv_delta[q]
                n_far += abs(x) >= X_SERIES
                f[q] = sc[_P_F0M * L + l] * _g_series(x)
        if n_far > 0:
            for j in range(nc):
                for l in range(L):
                    q = j * L + l
                    f[q] = sc[_P_F0M * L + l] * _g((y[q] - y[q + L]) * inv_delta[q])
    else:
        for q in range(nc * L):
            f[q] = klin_m[q] * (y[q] - y[q + L])
    off = n * L  # dy = [v, (f_{j-1} - f_j)/m - v/tau], first and last particle with fa, fe
    for l in range(L):
        dy[l] = y[off + l]
        dy[off + l] = fa[l] - f[l] - sc[_P_DAMP * L + l] * y[off + l]
    for j in range(1, nc):
        for l in range(L):
            q = j * L + l
            dy[q] = y[off + q]
            dy[off + q] = f[q - L] - f[q] - sc[_P_DAMP * L + l] * y[off + q]
    for l in range(L):
        q = nc * L + l
        dy[q] = y[off + q]
        dy[off + q] = f[q - L] - fe[l] - sc[_P_DAMP * L + l] * y[off + q]


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _rhs_any(t, y, dy, f, fa, fe, inv_delta, klin_m, sc, ex, L):
    """Right-hand side of one chain (L = 1, ``_rhs``) or of L chains in lane-major layout."""
    if L == 1:
        _rhs(t, y, dy, f, inv_delta, klin_m, sc, ex[0])
    else:
        _rhs_lanes(t, y, dy, f, fa, fe, inv_delta, klin_m, sc, ex, L)


# ----------------------------------------------------------------------------------------------
# DOP853 core (compiled): one chain (L = 1) or L chains in lock step
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _interpolant(F, y, q, x, x1):
    """Hairer's 7th-order dense output of component q at x = (t - t_n)/h: Horner form of
    SciPy's Dop853DenseOutput with its alternating factors x and 1 - x."""
    return ((((((F[6, q] * x + F[5, q]) * x1 + F[4, q]) * x + F[3, q]) * x1
              + F[2, q]) * x + F[1, q]) * x1 + F[0, q]) * x + y[q]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _dop853(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
            max_steps, C, rec, out_u, out_v, dest, L):
    """Integrate L chains from y = 0 at t = 0 to t_end; write u, v of particles ``rec`` on the grid.

    State and parameter vectors are flat and lane-major (index i*L + l: component i, chain l);
    with L = 1 that is the plain layout of one chain. ``ex`` has shape (L, N_EXC); out_u and
    out_v have shape (rows, n_t, rec.size), chain l writes row dest[l] (out_u may have 0
    columns: velocities only).

    L = 1 is SciPy's DOP853 step by step. For L > 1 the chains share one step size, accepted
    only when *every* chain's own SciPy error norm is below 1, so each meets its tolerance.
    The stage sums, error estimates and dense-output coefficients are the generated fused loops
    of ``_dop853_stages`` (SciPy's tableau as literals). Returns
    (status, n_steps, n_rejected, n_rhs, t_reached).
    """
    nL = atol_vec.size
    n = nL // L  # state components per chain
    npart = n // 2
    K = np.zeros((N_STAGES_EXTENDED, nL))  # K[0] = f(t, y) (first same as last: K[12] -> K[0])
    y = np.zeros(nL)
    y_new = np.empty(nL)
    ytmp = np.empty(nL)
    err5 = np.empty(nL)
    err3 = np.empty(nL)
    F = np.empty((7, nL))
    f_sc = np.empty((npart - 1) * L)
    fa = np.empty(L)
    fe = np.empty(L)
    e5l = np.empty(L)
    e3l = np.empty(L)
    ysl = np.empty(L)
    nrec = rec.size
    rec_u = out_u.shape[2] > 0
    for l in range(L):
        for k in range(nrec):
            out_v[dest[l], 0, k] = 0.0
            if rec_u:
                out_u[dest[l], 0, k] = 0.0
    t = 0.0
    _rhs_any(t, y, K[0], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
    n_rhs = 1
    # Initial step: SciPy's select_initial_step (Hairer-Norsett-Wanner II.4, order 7). From
    # y0 = 0 its d0 vanishes, so h0 = 1e-6 and the scale is atol; per chain, smallest of the group.
    h0 = min(1e-6, t_end)
    for q in range(nL):
        ytmp[q] = h0 * K[0, q]
    _rhs_any(t + h0, ytmp, err5, f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
    n_rhs += 1
    h_abs = min(100 * h0, t_end, max_step)
    for l in range(L):
        d1 = 0.0
        d2 = 0.0
        for i in range(n):
            q = i * L + l
            d1 += (K[0, q] / atol_vec[q]) ** 2
            d2 += ((err5[q] - K[0, q]) / atol_vec[q]) ** 2
        d1 = np.sqrt(d1 / n)
        d2 = np.sqrt(d2 / n) / h0
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
        h_abs = min(h_abs, h1)

    n_steps = 0
    n_rej = 0
    i_grid = 1
    err_exp = -1.0 / 8.0
    while t < t_end:
        if n_steps >= max_steps:
            return MAX_STEPS, n_steps, n_rej, n_rhs, t
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return TOO_SMALL_STEP, n_steps, n_rej, n_rhs, t
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            # ---- one RK step (SciPy rk_step) ----
            for s in range(1, N_STAGES):
                stage_state(s, y, K, h, ytmp)
                _rhs_any(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            step_solution(y, K, h, y_new)
            _rhs_any(t + h, y_new, K[N_STAGES], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            n_rhs += N_STAGES
            # ---- error norm of each chain (SciPy DOP853._estimate_error_norm) ----
            error_estimates(K, err5, err3)
            for l in range(L):
                e5l[l] = 0.0
                e3l[l] = 0.0
                ysl[l] = 0.0
            for i in range(n):  # per-lane sums (a scalar sum here would stop the vectorisation)
                for l in range(L):
                    q = i * L + l
                    sc_q = atol_vec[q] + max(abs(y[q]), abs(y_new[q])) * rtol
                    q5 = err5[q] / sc_q
                    q3 = err3[q] / sc_q
                    e5l[l] += q5 * q5
                    e3l[l] += q3 * q3
                    ysl[l] += y_new[q]
            ysum = 0.0
            for l in range(L):
                ysum += ysl[l]
            if not math.isfinite(ysum):
                return NON_FINITE, n_steps, n_rej, n_rhs, t
            err_norm = 0.0
            for l in range(L):
                if e5l[l] != 0.0 or e3l[l] != 0.0:
                    e = h_abs * e5l[l] / np.sqrt((e5l[l] + 0.01 * e3l[l]) * n)
                    if e > err_norm:
                        err_norm = e
            if not math.isfinite(err_norm):
                return NON_FINITE, n_steps, n_rej, n_rhs, t
            if err_norm < 1.0:
                if err_norm == 0.0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * err_norm**err_exp)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(0.2, 0.9 * err_norm**err_exp)
            rejected = True
            n_rej += 1
        n_steps += 1
        # ---- dense output onto the sampling grid (SciPy DOP853._dense_output_impl) ----
        j_end = i_grid
        while j_end < n_t and j_end * dt_sample <= t_new:
            j_end += 1
        if j_end > i_grid:
            for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
                stage_state(s, y, K, h, ytmp)
                _rhs_any(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            n_rhs += N_STAGES_EXTENDED - N_STAGES - 1
            q0 = 0 if rec_u else npart * L  # interpolate velocities only unless u is recorded
            dense_coefficients(y, y_new, K, h, F, q0, nL)
            for jg in range(i_grid, j_end):
                x = (jg * dt_sample - t) / h
                x1 = 1.0 - x
                if L == 1:
                    r0 = dest[0]
                    for kk in range(nrec):
                        out_v[r0, jg, kk] = _interpolant(F, y, npart + rec[kk], x, x1)
                    if rec_u:
                        for kk in range(nrec):
                            out_u[r0, jg, kk] = _interpolant(F, y, rec[kk], x, x1)
                else:  # loops over the lanes vectorise
                    for kk in range(nrec):
                        base = (npart + rec[kk]) * L
                        for l in range(L):
                            out_v[dest[l], jg, kk] = _interpolant(F, y, base + l, x, x1)
                        if rec_u:
                            base = rec[kk] * L
                            for l in range(L):
                                out_u[dest[l], jg, kk] = _interpolant(F, y, base + l, x, x1)
            i_grid = j_end
        t = t_new
        for q in range(nL):
            y[q] = y_new[q]
            K[0, q] = K[N_STAGES, q]
    return OK, n_steps, n_rej, n_rhs, t


@nb.njit(cache=True, parallel=True, error_model="numpy", fastmath={"contract"})
def _dop853_groups(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
                   max_steps, C, rec, out_v, dest, stats, L):
    """G groups of L chains (rows: flat lane-major parameter blocks), ``prange`` over groups;
    chain l of group g writes row dest[g, l] of out_v."""
    G = inv_delta.shape[0]
    no_u = np.empty((1, 1, 0))
    for g in nb.prange(G):
        status, n_steps, n_rej, n_rhs, t_reached = _dop853(
            inv_delta[g], klin_m[g], sc[g], ex[g], t_end, dt_sample, n_t, rtol, atol_vec[g],
            max_step, max_steps, C, rec, no_u, out_v, dest[g], L)
        stats[g, 0] = status
        stats[g, 1] = n_steps
        stats[g, 2] = n_rej
        stats[g, 3] = n_rhs
        stats[g, 4] = t_reached


# ----------------------------------------------------------------------------------------------
# Python side: packing parameters, public API
# ----------------------------------------------------------------------------------------------
def excitation_params(exc: Excitation) -> NDArray[np.float64]:
    """The compiled code's parameter vector of an excitation (layout in the module source)."""
    if isinstance(exc, Chirp):
        return np.array([0.0, exc.amplitude_m, exc.f_start_hz, exc.f_end_hz, exc.sweep_s, exc.taper_s])
    if isinstance(exc, GaussianPulse):
        return np.array([1.0, exc.amplitude_m, exc.f_center_hz, exc.fwhm_s, exc.t0_s, 0.0])
    raise TypeError(f"fast path: unknown excitation {exc!r}; expected excitation.Chirp or GaussianPulse")


def chain_params(chain: Chain, model: Model) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(inv_delta, k_lin/m, scalars) of one chain for the compiled right-hand side.

    ``Chain`` refuses non-finite or non-positive beta, mass, F0 and springs at construction, so
    a NaN stiffness never reaches the kernel (where it could be mistaken for an open contact)."""
    m = chain.mass
    sc = np.zeros(N_SCALARS)
    sc[_P_F0M] = chain.precompression_N / m
    sc[_P_INVDA] = 1.0 / chain.delta_actuator
    sc[_P_INVDE] = 1.0 / chain.delta_wall
    sc[_P_KAM] = chain.k_actuator / m
    sc[_P_KEM] = chain.k_wall / m
    sc[_P_DAMP] = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    sc[_P_HERTZ] = 1.0 if model.contact == "hertz" else 0.0
    return 1.0 / chain.delta, chain.k / m, sc


def atol_vector(chain: Chain, exc: Excitation, solver: Solver,
                scale: tuple[float, float] | None = None) -> NDArray[np.float64]:
    """Absolute tolerances as in ``dynamics.simulate``: atol*A (u) and atol*A*omega_max (v).

    ``scale`` = (A, omega_max) from ``dynamics.velocity_scale`` if already computed."""
    n = chain.n_particles
    A, omega_max = velocity_scale(chain, exc) if scale is None else scale
    return np.concatenate((np.full(n, solver.atol * A), np.full(n, solver.atol * A * omega_max)))


def _grid(duration_s: float, dt: float) -> tuple[int, NDArray[np.float64]]:
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
    n_t = int(round(duration_s / dt)) + 1
    return n_t, np.arange(n_t) * dt


def _check_method(solver: Solver) -> None:
    if solver.method not in FAST_METHODS:
        raise ValueError(f"solver.method {solver.method!r} is neither a SciPy method nor a compiled one; "
                         f"choose one of {FAST_METHODS} or dynamics.SCIPY_METHODS")


_WARM = False
_DEST1 = np.zeros(1, dtype=np.int64)  # one chain writes row 0


def _ensure_compiled() -> None:
    """Compile (or load from the cache) the single-chain kernel on a 2-particle toy problem, so
    that ``Simulation.wall_time_s`` measures integration only (loading takes ~0.8 s warm)."""
    global _WARM
    if _WARM:
        return
    sc = np.zeros(N_SCALARS)
    sc[_P_F0M] = sc[_P_INVDA] = sc[_P_INVDE] = sc[_P_HERTZ] = 1.0
    out = np.empty((1, 3, 2))
    _dop853(np.ones(1), np.ones(1), sc, np.array([[1.0, 0.0, 1.0, 1.0, 1.0, 0.0]]), 2e-6, 1e-6, 3, 1e-3,
            np.ones(4), math.inf, 1000, _C, np.arange(2, dtype=np.int64), out, out.copy(), _DEST1, 1)
    _WARM = True


def simulate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
             max_steps: int = 20_000_000) -> Simulation:
    """Compiled DOP853 solution of Eq. (4), (6a), (6b) from rest, sampled every ``dt_sample_s``.

    Same contract as ``dynamics.simulate`` (which dispatches here for ``method="dop853-numba"``).
    Raises SimulationError if the step size collapses, a state is non-finite or ``max_steps``
    is exceeded (stiff problem: see ``numerics.choose_method``). ``method="radau-numba"``
    runs the stiff path (the compiled Radau IIA of ``granular_wsl.radau``).
    """
    _check_method(solver)
    if solver.method == "radau-numba":
        from . import radau

        return radau.simulate(chain, exc, model, solver, duration_s, max_steps)
    n = chain.n_particles
    n_t, t_grid = _grid(duration_s, solver.dt_sample_s)
    inv_delta, klin_m, sc = chain_params(chain, model)
    atol = atol_vector(chain, exc, solver)
    ex = excitation_params(exc)
    rec = np.arange(n, dtype=np.int64)
    out_u = np.empty((n_t, n))  # every row is written by the kernel when it returns OK
    out_v = np.empty((n_t, n))
    t_end = float(t_grid[-1])
    _ensure_compiled()
    start = time.perf_counter()
    status, n_steps, n_rej, n_rhs, t_reached = _dop853(
        inv_delta, klin_m, sc, ex[None, :], t_end, solver.dt_sample_s, n_t, solver.rtol, atol,
        float(solver.max_step_s), int(max_steps), _C, rec, out_u[None], out_v[None], _DEST1, 1)
    wall = time.perf_counter() - start
    return finish_run(chain, model, solver, t_grid, ex, out_u, out_v, status, n_steps, n_rhs, t_reached, wall,
                      {"n_rejected": int(n_rej)}, hint="; for stiff cases use method 'radau-numba' or 'Radau' "
                      "(method 'auto' routes automatically)")


def finish_run(chain: Chain, model: Model, solver: Solver, t_grid: NDArray[np.float64], ex: NDArray[np.float64],
               out_u: NDArray[np.float64], out_v: NDArray[np.float64], status: int, n_steps: int, n_rhs: int,
               t_reached: float, wall: float, extra: dict, hint: str = "") -> Simulation:
    """A compiled kernel's outputs as a ``Simulation``: SimulationError for a failed status or a
    non-finite sample (nothing is returned then), else the drive record the kernel saw and the
    wall force. Shared by ``dop853-numba`` and ``radau-numba``."""
    if status != OK:
        raise SimulationError(f"{solver.method}: {_STATUS_TEXT[status]} at t = {t_reached:.6g} s "
                              f"after {n_steps} steps (chain {chain.name!r}){hint}")
    if not (np.all(np.isfinite(out_u)) and np.all(np.isfinite(out_v))):
        raise SimulationError(f"{solver.method}: non-finite sampled values (chain {chain.name!r})")
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=u0_compiled(t_grid, ex),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=f"granular_wsl.fast.{solver.method}",
                      rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps), n_rhs=int(n_rhs),
                      wall_time_s=wall, extra=extra)


@dataclass
class BatchResult:
    """Velocities of M chains on the common grid t: v[m, i, k] of particle ``record[k]``."""

    t: NDArray[np.float64]
    v: NDArray[np.float64]  # (M, n_t, n_record) m/s
    record: NDArray[np.int64]
    n_steps: NDArray[np.int64]
    n_rejected: NDArray[np.int64]
    n_rhs: NDArray[np.int64]
    wall_time_s: float
    n_threads: int


def simulate_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                   solver: Solver, duration_s: float, record: Sequence[int] | None = None,
                   max_steps: int = 20_000_000, lanes: int = 16,
                   out: NDArray[np.float64] | None = None) -> BatchResult:
    """Advance M chains (same N; any angles, F0, drive amplitudes or frequencies) in one call.

    ``lanes = 1``: every chain keeps its own adaptive step (results equal the single-chain
    path's bit for bit). ``lanes = L > 1`` (default 16): groups of L chains advance in lock step
    with one step size, accepted only when *each* chain's own SciPy error norm is below one,
    so every chain meets the tolerance; the loops then run over the L chains and vectorise
    (SIMD). Groups (or chains) are spread over ``numba.get_num_threads()`` threads.
    ``record`` picks the particles (0-based) whose velocities are stored (default all).
    ``out``: optional C-contiguous float64 array of shape (M, n_t, len(record)) to write the
    velocities into (a sweep running many batches reuses one buffer instead of faulting in
    fresh memory for every batch); ``BatchResult.v`` is then ``out``.
    Raises SimulationError naming the first chain (or group) that failed.
    """
    if solver.method != "dop853-numba":
        raise ValueError(f"simulate_batch runs the compiled DOP853 only: solver.method must be 'dop853-numba', "
                         f"got {solver.method!r} (stiff chains: one dynamics.simulate per chain with 'radau-numba')")
    M = len(chains)
    if M == 0 or len(excitations) != M:
        raise ValueError(f"simulate_batch needs as many excitations as chains (>0), got {M} chains "
                         f"and {len(excitations)} excitations")
    n = chains[0].n_particles
    for c in chains:
        if c.n_particles != n:
            raise ValueError(f"simulate_batch: chain {c.name!r} has {c.n_particles} particles, the first "
                             f"has {n}; batch chains of equal length")
    n_t, t_grid = _grid(duration_s, solver.dt_sample_s)
    rec = np.arange(n, dtype=np.int64) if record is None else np.asarray(record, dtype=np.int64)
    if rec.size == 0 or rec.min() < 0 or rec.max() >= n:
        raise ValueError(f"record must list particle indices in [0, {n - 1}], got {record!r}")
    inv_delta = np.empty((M, n - 1))
    klin_m = np.empty((M, n - 1))
    sc = np.empty((M, N_SCALARS))
    ex = np.empty((M, N_EXC))
    atol = np.empty((M, 2 * n))
    omega_max = np.empty(M)
    for m, (c, e) in enumerate(zip(chains, excitations)):
        inv_delta[m], klin_m[m], sc[m] = chain_params(c, model)
        ex[m] = excitation_params(e)
        amp, omega_max[m] = velocity_scale(c, e)
        atol[m] = atol_vector(c, e, solver, (amp, omega_max[m]))
    if not (isinstance(lanes, int) and lanes >= 1):
        raise ValueError(f"simulate_batch: lanes must be a positive integer, got {lanes!r}")
    L = lanes
    G = -(-M // L)
    # Lock-step groups take the smallest step of their chains, so group chains that need
    # similar steps: sorted by the drive's top frequency, then by the chain's top eigenfrequency
    # (10-30 % fewer steps than arbitrary groups in a frequency sweep; no effect when L = 1).
    order = np.lexsort((omega_max, [drive_max_frequency_hz(e) for e in excitations])) if L > 1 else np.arange(M)
    # pad the last group with copies of its last chain; a copy computes the same numbers bit
    # for bit in the same thread, so it may write the same output row
    slots = np.r_[order, np.full(G * L - M, order[-1])]
    dest = slots.reshape(G, L)

    def lane_major(a: NDArray[np.float64]) -> NDArray[np.float64]:  # (M, k) -> (G, k*L), i*L + l
        b = a[slots].reshape(G, L, -1)
        return np.ascontiguousarray(b.transpose(0, 2, 1).reshape(G, -1))

    shape = (M, n_t, rec.size)
    if out is None:
        out = np.empty(shape)
    elif not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
              and out.flags.c_contiguous and out.flags.writeable):
        raise ValueError(f"simulate_batch: out must be a writeable C-contiguous float64 array of shape {shape} "
                         f"(chains, grid points, recorded particles), got "
                         f"{getattr(out, 'shape', type(out))} {getattr(out, 'dtype', '')}")
    gstats = np.zeros((G, 5))
    start = time.perf_counter()
    _dop853_groups(lane_major(inv_delta), lane_major(klin_m), lane_major(sc),
                   np.ascontiguousarray(ex[slots].reshape(G, L, N_EXC)), float(t_grid[-1]),
                   solver.dt_sample_s, n_t, solver.rtol, lane_major(atol), float(solver.max_step_s),
                   int(max_steps), _C, rec, out, dest, gstats, L)
    wall = time.perf_counter() - start
    out_v = out
    group_of = np.empty(M, dtype=np.int64)
    group_of[order] = np.arange(M) // L
    stats = gstats[group_of]  # a chain reports its group's steps (its own when L = 1)
    bad = np.flatnonzero(stats[:, 0] != OK)
    if bad.size:
        m = int(bad[0])
        raise SimulationError(f"batch chain {m} ({chains[m].name!r}): {_STATUS_TEXT[int(stats[m, 0])]} at "
                              f"t = {stats[m, 4]:.6g} s")
    return BatchResult(t=t_grid, v=out_v, record=rec, n_steps=stats[:, 1].astype(np.int64),
                       n_rejected=stats[:, 2].astype(np.int64), n_rhs=stats[:, 3].astype(np.int64),
                       wall_time_s=wall, n_threads=int(nb.get_num_threads()))


def rhs_compiled(chain: Chain, exc: Excitation, model: Model, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
    """One evaluation of the compiled right-hand side (for tests against ``dynamics.make_rhs``)."""
    inv_delta, klin_m, sc = chain_params(chain, model)
    dy = np.empty_like(y, dtype=float)
    _rhs(float(t), np.asarray(y, float), dy, np.empty(chain.n_particles - 1), inv_delta, klin_m, sc,
         excitation_params(exc))
    return dy
