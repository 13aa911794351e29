"""Compiled integrator for Eq. (4) with the boundary equations (6a)/(6b): DOP853 in numba.

This is the fast path behind ``dynamics.simulate(..., Solver(method="dop853-numba"))`` and the
batch path :func:`simulate_batch` (M chains in one call, ``numba.prange`` over chains).

Algorithm. Dormand-Prince 8(5,3) with Hairer's 7th-order dense output, a literal transcription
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
|x| < 0.05 of the static state (the paper's drives: |x| ~ 1e-3), the binomial series of g to 11
terms (Horner, no sqrt or division; truncation < 3.3e-18 relative). All three forms agree to
3 ulp (tested). The clamp
is exact: x <= -1 gives s = 0 and g = -1 (the contact carries no force, F_j = 0). The clamp is
written ``if x < -1: x = -1``, which leaves NaN untouched, so a NaN overlap is never read as an
open contact; any non-finite state stops the run with ``SimulationError``.

Excitations. ``Chirp`` and ``GaussianPulse`` of ``excitation.py`` are re-implemented inside
numba with the same formulas, coded as a parameter vector (see :func:`excitation_params`);
``tests/test_fast.py`` checks them against ``excitation.actuator_displacement``.

Compile cost. Everything is ``cache=True``: the first call in a fresh environment compiles
(cold), later processes load the cache from ``__pycache__`` (warm). ``benchmarks/speed.py``
prints both.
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
from .dynamics import Model, Simulation, SimulationError, Solver, actuator_displacement, velocity_scale, wall_force
from .excitation import Chirp, Excitation, GaussianPulse

#: methods served by this module (``dynamics.simulate`` dispatches every non-SciPy name here)
FAST_METHODS: tuple[str, ...] = ("dop853-numba",)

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
@nb.njit(cache=True, error_model="numpy")  # not inlined: inlining its branches slows _rhs 2x
def _u0(t: float, ex: NDArray[np.float64]) -> float:
    """Actuator displacement u0(t), same formulas as ``excitation.actuator_displacement``.

    The only change is that whole cycles are removed from the phase before the sine (libm's
    sine is ~5x slower beyond |x| ~ pi); the result differs from NumPy's by the rounding of the
    phase itself, a few ulp of 2 pi f t (tested).
    """
    A = ex[1]
    if ex[0] == 0.0:  # chirp
        f1 = ex[2]
        f2 = ex[3]
        T = ex[4]
        r = ex[5]
        if t < 0.0 or t > T:
            return 0.0
        cycles = f1 * t + (f2 - f1) * t**2 / (2 * T)
        phase = 2 * np.pi * (cycles - np.floor(cycles + 0.5))  # same sine, argument in [-pi, pi]
        w = 1.0
        if r > 0.0:
            if t < r:
                w = np.sin(np.pi * t / (2 * r)) ** 2
            if t > T - r:
                w = np.sin(np.pi * (T - t) / (2 * r)) ** 2
        return A * w * np.sin(phase)
    # Gaussian-modulated sine
    fc = ex[2]
    fwhm = ex[3]
    s = t - ex[4]
    env = np.exp(-4 * math.log(2.0) * s**2 / fwhm**2)
    cycles = fc * s
    return A * env * np.sin(2 * np.pi * (cycles - np.floor(cycles + 0.5)))


@nb.njit(cache=True, error_model="numpy")
def u0_compiled(t: NDArray[np.float64], ex: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled u0(t) (for tests against ``excitation.actuator_displacement``)."""
    out = np.empty(t.size)
    for i in range(t.size):
        out[i] = _u0(t[i], ex)
    return out


@nb.njit(cache=True, inline="always", error_model="numpy")
def _g(x: float) -> float:
    """(1 + x)_+^{3/2} - 1, cancellation-free; NaN stays NaN (a NaN is never an open contact)."""
    if x < -1.0:
        x = -1.0
    s = np.sqrt(1.0 + x)
    return x * (2.0 + x + s) / (1.0 + s)


#: below this |x| the binomial series of g is used (remainder < 3.3e-18 relative, see _g_series)
X_SERIES = 0.05


@nb.njit(cache=True, inline="always", error_model="numpy")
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


@nb.njit(cache=True, error_model="numpy")
def hertz_g_series_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled series form of g (tests; valid for |x| < X_SERIES)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = _g_series(x[i])
    return out


@nb.njit(cache=True, error_model="numpy")
def hertz_g_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled g(x) (for tests against ``dynamics.hertz_dynamic_force``)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = _g(x[i])
    return out


@nb.njit(cache=True, inline="always", error_model="numpy")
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
        xmax = 0.0
        for j in range(nc):
            x = (y[j] - y[j + 1]) * inv_delta[j]
            f[j] = x
            ax = abs(x)
            if ax > xmax:
                xmax = ax
        if xmax < X_SERIES:  # all contacts near the static state: exact-to-rounding series
            for j in range(nc):
                f[j] = F0m * _g_series(f[j])
        else:
            for j in range(nc):
                f[j] = F0m * _g(f[j])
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
# DOP853 core (compiled)
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy")
def _rms_scaled(x: NDArray[np.float64], scale: NDArray[np.float64]) -> float:
    s = 0.0
    for i in range(x.size):
        q = x[i] / scale[i]
        s += q * q
    return np.sqrt(s / x.size)


@nb.njit(cache=True, error_model="numpy")
def _dop853_core(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
                 max_steps, A, B, C, E3, E5, D, rec, out_u, out_v):
    """Integrate from y = 0 at t = 0 to t_end; write u, v of particles ``rec`` on the grid.

    out_u/out_v have shape (n_t, rec.size) (out_u may have 0 columns: velocities only).
    Returns (status, n_steps, n_rejected, n_rhs, t_reached).
    """
    n = 2 * (inv_delta.size + 1)
    npart = n // 2
    K = np.zeros((N_STAGES_EXTENDED, n))
    y = np.zeros(n)
    y_new = np.empty(n)
    ytmp = np.empty(n)
    scale = np.empty(n)
    err5 = np.empty(n)
    err3 = np.empty(n)
    F = np.empty((7, n))
    scratch = np.empty(npart - 1)
    f = np.empty(n)
    f_new = np.empty(n)
    rec_u = out_u.shape[1] > 0
    nrec = rec.size
    for k in range(nrec):
        out_v[0, k] = 0.0
        if rec_u:
            out_u[0, k] = 0.0

    t = 0.0
    _rhs(t, y, f, scratch, inv_delta, klin_m, sc, ex)
    n_rhs = 1
    # initial step, SciPy's select_initial_step (Hairer-Norsett-Wanner II.4), order 7
    for i in range(n):
        scale[i] = atol_vec[i] + abs(y[i]) * rtol
    d0 = _rms_scaled(y, scale)
    d1 = _rms_scaled(f, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for i in range(n):
        ytmp[i] = y[i] + h0 * f[i]
    _rhs(t + h0, ytmp, err5, scratch, inv_delta, klin_m, sc, ex)
    n_rhs += 1
    for i in range(n):
        err5[i] = err5[i] - f[i]
    d2 = _rms_scaled(err5, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    h_abs = min(100 * h0, h1, t_end, max_step)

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
            for i in range(n):
                K[0, i] = f[i]
            for s in range(1, N_STAGES):
                for i in range(n):
                    ytmp[i] = 0.0
                for k in range(s):
                    a = A[s, k]
                    if a != 0.0:
                        for i in range(n):
                            ytmp[i] += a * K[k, i]
                for i in range(n):
                    ytmp[i] = y[i] + h * ytmp[i]
                _rhs(t + C[s] * h, ytmp, K[s], scratch, inv_delta, klin_m, sc, ex)
            for i in range(n):
                ytmp[i] = 0.0
            for k in range(N_STAGES):
                b = B[k]
                if b != 0.0:
                    for i in range(n):
                        ytmp[i] += b * K[k, i]
            for i in range(n):
                y_new[i] = y[i] + h * ytmp[i]
            _rhs(t + h, y_new, f_new, scratch, inv_delta, klin_m, sc, ex)
            for i in range(n):
                K[N_STAGES, i] = f_new[i]
            n_rhs += N_STAGES
            # ---- error estimate (SciPy DOP853._estimate_error_norm) ----
            for i in range(n):
                err5[i] = 0.0
                err3[i] = 0.0
            for k in range(N_STAGES + 1):
                c5 = E5[k]
                c3 = E3[k]
                if c5 != 0.0 or c3 != 0.0:
                    for i in range(n):
                        err5[i] += c5 * K[k, i]
                        err3[i] += c3 * K[k, i]
            e5n = 0.0
            e3n = 0.0
            ysum = 0.0
            for i in range(n):
                sc_i = atol_vec[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                q5 = err5[i] / sc_i
                q3 = err3[i] / sc_i
                e5n += q5 * q5
                e3n += q3 * q3
                ysum += y_new[i]
            if not math.isfinite(ysum):
                return NON_FINITE, n_steps, n_rej, n_rhs, t
            if e5n == 0.0 and e3n == 0.0:
                err_norm = 0.0
            else:
                err_norm = h_abs * e5n / np.sqrt((e5n + 0.01 * e3n) * n)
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
                for i in range(n):
                    ytmp[i] = 0.0
                for k in range(s):
                    a = A[s, k]
                    if a != 0.0:
                        for i in range(n):
                            ytmp[i] += a * K[k, i]
                for i in range(n):
                    ytmp[i] = y[i] + h * ytmp[i]
                _rhs(t + C[s] * h, ytmp, K[s], scratch, inv_delta, klin_m, sc, ex)
            n_rhs += N_STAGES_EXTENDED - N_STAGES - 1
            for i in range(n):
                dyi = y_new[i] - y[i]
                F[0, i] = dyi
                F[1, i] = h * K[0, i] - dyi
                F[2, i] = 2 * dyi - h * (f_new[i] + K[0, i])
            for r in range(4):
                for i in range(n):
                    F[3 + r, i] = 0.0
                for k in range(N_STAGES_EXTENDED):
                    dk = D[r, k]
                    if dk != 0.0:
                        for i in range(n):
                            F[3 + r, i] += dk * K[k, i]
                for i in range(n):
                    F[3 + r, i] *= h
            i0 = 0 if rec_u else npart  # interpolate velocities only unless u is recorded
            for jg in range(i_grid, j_end):
                x = (jg * dt_sample - t) / h
                x1 = 1.0 - x
                # Horner form of SciPy's Dop853DenseOutput, alternating factors x and 1 - x
                for i in range(i0, n):
                    ytmp[i] = ((((((F[6, i] * x + F[5, i]) * x1 + F[4, i]) * x + F[3, i]) * x1
                                 + F[2, i]) * x + F[1, i]) * x1 + F[0, i]) * x + y[i]
                for kk in range(nrec):
                    p = rec[kk]
                    out_v[jg, kk] = ytmp[p + npart]
                    if rec_u:
                        out_u[jg, kk] = ytmp[p]
            i_grid = j_end
        t = t_new
        for i in range(n):
            y[i] = y_new[i]
            f[i] = f_new[i]
    return OK, n_steps, n_rej, n_rhs, t


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _dop853_batch(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
                  max_steps, A, B, C, E3, E5, D, rec, out_v, stats):
    """M independent chains (rows of the parameter arrays), ``prange`` over chains."""
    M = inv_delta.shape[0]
    no_u = np.empty((0, 0))
    for m in nb.prange(M):
        status, n_steps, n_rej, n_rhs, t_reached = _dop853_core(
            inv_delta[m], klin_m[m], sc[m], ex[m], t_end, dt_sample, n_t, rtol, atol_vec[m],
            max_step, max_steps, A, B, C, E3, E5, D, rec, no_u[:n_t, :0], out_v[m])
        stats[m, 0] = status
        stats[m, 1] = n_steps
        stats[m, 2] = n_rej
        stats[m, 3] = n_rhs
        stats[m, 4] = t_reached


# ----------------------------------------------------------------------------------------------
# Lock-step batch core: L chains share one step sequence, loops run over the lanes (SIMD)
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy")
def _rhs_lanes(t, y, dy, f, fa, fe, inv_delta, klin_m, sc, ex, L):
    """Right-hand side of L chains at once; arrays are flat, index i*L + l (component i, lane l).

    Same arithmetic as ``_rhs`` lane by lane (the series/exact switch is taken per group)."""
    n = y.size // L // 2
    nc = n - 1
    hertz = sc[_P_HERTZ * L] != 0.0
    for l in range(L):
        u0 = _u0(t, ex[l])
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
    m = nc * L
    if hertz:
        xmax = 0.0
        for q in range(m):
            x = (y[q] - y[q + L]) * inv_delta[q]
            f[q] = x
            ax = abs(x)
            if ax > xmax:
                xmax = ax
        if xmax < X_SERIES:
            for j in range(nc):
                for l in range(L):
                    f[j * L + l] = sc[_P_F0M * L + l] * _g_series(f[j * L + l])
        else:
            for j in range(nc):
                for l in range(L):
                    f[j * L + l] = sc[_P_F0M * L + l] * _g(f[j * L + l])
    else:
        for q in range(m):
            f[q] = klin_m[q] * (y[q] - y[q + L])
    off = n * L
    for q in range(off):
        dy[q] = y[off + q]
    for l in range(L):
        d = sc[_P_DAMP * L + l]
        dy[off + l] = fa[l] - f[l] - d * y[off + l]
        dy[off + nc * L + l] = f[(nc - 1) * L + l] - fe[l] - d * y[off + nc * L + l]
    for j in range(1, nc):
        for l in range(L):
            q = j * L + l
            dy[off + q] = f[q - L] - f[q] - sc[_P_DAMP * L + l] * y[off + q]


@nb.njit(cache=True, error_model="numpy")
def _dop853_lanes(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
                  max_steps, A, B, C, E3, E5, D, rec, out_v, L):
    """DOP853 for L chains in lock step: one step size for the group, accepted only when every
    chain's own error norm (SciPy's, per chain) is below 1, so each chain meets its tolerance.
    Flat arrays, index i*L + l. Writes out_v[l, grid, k]. Returns (status, steps, rejected, rhs, t)."""
    nL = atol_vec.size
    n = nL // L
    npart = n // 2
    K = np.zeros((N_STAGES_EXTENDED, nL))
    y = np.zeros(nL)
    y_new = np.empty(nL)
    ytmp = np.empty(nL)
    err5 = np.empty(nL)
    err3 = np.empty(nL)
    F = np.empty((7, nL))
    f_sc = np.empty((npart - 1) * L)
    fa = np.empty(L)
    fe = np.empty(L)
    f = np.empty(nL)
    f_new = np.empty(nL)
    e5l = np.empty(L)
    e3l = np.empty(L)
    nrec = rec.size
    for l in range(L):
        for k in range(nrec):
            out_v[l, 0, k] = 0.0
    t = 0.0
    _rhs_lanes(t, y, f, f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
    n_rhs = 1
    # initial step: SciPy's rule per chain (y0 = 0: h0 = 1e-6), the smallest over the group
    h0 = min(1e-6, t_end)
    for q in range(nL):
        ytmp[q] = h0 * f[q]
    _rhs_lanes(t + h0, ytmp, err5, f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
    n_rhs += 1
    h_abs = min(100 * h0, t_end, max_step)
    for l in range(L):
        d1 = 0.0
        d2 = 0.0
        for i in range(n):
            q = i * L + l
            d1 += (f[q] / atol_vec[q]) ** 2
            d2 += ((err5[q] - f[q]) / atol_vec[q]) ** 2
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
            for q in range(nL):
                K[0, q] = f[q]
            for s in range(1, N_STAGES):
                for q in range(nL):
                    ytmp[q] = 0.0
                for k in range(s):
                    a = A[s, k]
                    if a != 0.0:
                        for q in range(nL):
                            ytmp[q] += a * K[k, q]
                for q in range(nL):
                    ytmp[q] = y[q] + h * ytmp[q]
                _rhs_lanes(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            for q in range(nL):
                ytmp[q] = 0.0
            for k in range(N_STAGES):
                b = B[k]
                if b != 0.0:
                    for q in range(nL):
                        ytmp[q] += b * K[k, q]
            for q in range(nL):
                y_new[q] = y[q] + h * ytmp[q]
            _rhs_lanes(t + h, y_new, f_new, f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            for q in range(nL):
                K[N_STAGES, q] = f_new[q]
            n_rhs += N_STAGES
            for q in range(nL):
                err5[q] = 0.0
                err3[q] = 0.0
            for k in range(N_STAGES + 1):
                c5 = E5[k]
                c3 = E3[k]
                if c5 != 0.0 or c3 != 0.0:
                    for q in range(nL):
                        err5[q] += c5 * K[k, q]
                        err3[q] += c3 * K[k, q]
            for l in range(L):
                e5l[l] = 0.0
                e3l[l] = 0.0
            ysum = 0.0
            for i in range(n):
                for l in range(L):
                    q = i * L + l
                    sc_q = atol_vec[q] + max(abs(y[q]), abs(y_new[q])) * rtol
                    q5 = err5[q] / sc_q
                    q3 = err3[q] / sc_q
                    e5l[l] += q5 * q5
                    e3l[l] += q3 * q3
                    ysum += y_new[q]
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
        j_end = i_grid
        while j_end < n_t and j_end * dt_sample <= t_new:
            j_end += 1
        if j_end > i_grid:
            for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
                for q in range(nL):
                    ytmp[q] = 0.0
                for k in range(s):
                    a = A[s, k]
                    if a != 0.0:
                        for q in range(nL):
                            ytmp[q] += a * K[k, q]
                for q in range(nL):
                    ytmp[q] = y[q] + h * ytmp[q]
                _rhs_lanes(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            n_rhs += N_STAGES_EXTENDED - N_STAGES - 1
            v0 = npart * L  # velocities only
            for q in range(v0, nL):
                dyq = y_new[q] - y[q]
                F[0, q] = dyq
                F[1, q] = h * K[0, q] - dyq
                F[2, q] = 2 * dyq - h * (f_new[q] + K[0, q])
            for r in range(4):
                for q in range(v0, nL):
                    F[3 + r, q] = 0.0
                for k in range(N_STAGES_EXTENDED):
                    dk = D[r, k]
                    if dk != 0.0:
                        for q in range(v0, nL):
                            F[3 + r, q] += dk * K[k, q]
                for q in range(v0, nL):
                    F[3 + r, q] *= h
            for jg in range(i_grid, j_end):
                x = (jg * dt_sample - t) / h
                x1 = 1.0 - x
                for kk in range(nrec):
                    base = (npart + rec[kk]) * L
                    for l in range(L):
                        q = base + l
                        out_v[l, jg, kk] = ((((((F[6, q] * x + F[5, q]) * x1 + F[4, q]) * x + F[3, q]) * x1
                                              + F[2, q]) * x + F[1, q]) * x1 + F[0, q]) * x + y[q]
            i_grid = j_end
        t = t_new
        for q in range(nL):
            y[q] = y_new[q]
            f[q] = f_new[q]
    return OK, n_steps, n_rej, n_rhs, t


@nb.njit(cache=True, parallel=True, error_model="numpy")
def _dop853_lanes_batch(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol_vec, max_step,
                        max_steps, A, B, C, E3, E5, D, rec, out_v, stats, L):
    """Groups of L chains (flat lane-major parameter blocks), ``prange`` over groups."""
    G = inv_delta.shape[0]
    for g in nb.prange(G):
        status, n_steps, n_rej, n_rhs, t_reached = _dop853_lanes(
            inv_delta[g], klin_m[g], sc[g], ex[g], t_end, dt_sample, n_t, rtol, atol_vec[g],
            max_step, max_steps, A, B, C, E3, E5, D, rec, out_v[g], L)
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


def atol_vector(chain: Chain, exc: Excitation, solver: Solver) -> NDArray[np.float64]:
    """Absolute tolerances as in ``dynamics.simulate``: atol*A (u) and atol*A*omega_max (v)."""
    n = chain.n_particles
    A, omega_max = velocity_scale(chain, exc)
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


def _ensure_compiled() -> None:
    """Compile (or load from the cache) the single-chain kernel on a 2-particle toy problem, so
    that ``Simulation.wall_time_s`` measures integration only (loading takes ~0.8 s warm)."""
    global _WARM
    if _WARM:
        return
    sc = np.zeros(N_SCALARS)
    sc[_P_F0M] = sc[_P_INVDA] = sc[_P_INVDE] = sc[_P_HERTZ] = 1.0
    out = np.empty((3, 2))
    _dop853_core(np.ones(1), np.ones(1), sc, np.array([1.0, 0.0, 1.0, 1.0, 1.0, 0.0]), 2e-6, 1e-6, 3, 1e-3,
                 np.ones(4), math.inf, 1000, _A, _B, _C, _E3, _E5, _D, np.arange(2, dtype=np.int64), out, out.copy())
    _WARM = True


def simulate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
             max_steps: int = 20_000_000) -> Simulation:
    """Compiled DOP853 solution of Eq. (4), (6a), (6b) from rest, sampled every ``dt_sample_s``.

    Same contract as ``dynamics.simulate`` (which dispatches here for ``method="dop853-numba"``).
    Raises SimulationError if the step size collapses, a state is non-finite or ``max_steps``
    is exceeded (stiff problem: see ``numerics.choose_method``).
    """
    _check_method(solver)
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
    status, n_steps, n_rej, n_rhs, t_reached = _dop853_core(
        inv_delta, klin_m, sc, ex, t_end, solver.dt_sample_s, n_t, solver.rtol, atol,
        float(solver.max_step_s), int(max_steps), _A, _B, _C, _E3, _E5, _D, rec, out_u, out_v)
    wall = time.perf_counter() - start
    if status != OK:
        raise SimulationError(f"{solver.method}: {_STATUS_TEXT[status]} at t = {t_reached:.6g} s "
                              f"after {n_steps} steps (chain {chain.name!r}); for stiff cases use "
                              "method 'Radau' (numerics.choose_method routes automatically)")
    if not (np.all(np.isfinite(out_u)) and np.all(np.isfinite(out_v))):
        raise SimulationError(f"{solver.method}: non-finite sampled values (chain {chain.name!r})")
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=actuator_displacement(exc, t_grid),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=f"granular_wsl.fast.{solver.method}",
                      rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps), n_rhs=int(n_rhs),
                      wall_time_s=wall, extra={"n_rejected": int(n_rej)})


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
                   max_steps: int = 20_000_000, lanes: int = 16) -> BatchResult:
    """Advance M chains (same N; any angles, F0, drive amplitudes or frequencies) in one call.

    ``lanes = 1``: every chain keeps its own adaptive step (results equal the single-chain
    path's bit for bit). ``lanes = L > 1`` (default 16): groups of L chains advance in lock step
    with one step size, accepted only when *each* chain's own SciPy error norm is below one,
    so every chain meets the tolerance; the loops then run over the L chains and vectorise
    (SIMD). Groups (or chains) are spread over ``numba.get_num_threads()`` threads.
    ``record`` picks the particles (0-based) whose velocities are stored (default all).
    Raises SimulationError naming the first chain (or group) that failed.
    """
    _check_method(solver)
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
    for m, (c, e) in enumerate(zip(chains, excitations)):
        inv_delta[m], klin_m[m], sc[m] = chain_params(c, model)
        ex[m] = excitation_params(e)
        atol[m] = atol_vector(c, e, solver)
    if not (isinstance(lanes, int) and lanes >= 1):
        raise ValueError(f"simulate_batch: lanes must be a positive integer, got {lanes!r}")
    if lanes == 1:
        out_v = np.empty((M, n_t, rec.size))
        stats = np.zeros((M, 5))
        start = time.perf_counter()
        _dop853_batch(inv_delta, klin_m, sc, ex, float(t_grid[-1]), solver.dt_sample_s, n_t, solver.rtol,
                      atol, float(solver.max_step_s), int(max_steps), _A, _B, _C, _E3, _E5, _D, rec, out_v, stats)
        wall = time.perf_counter() - start
    else:
        L = lanes
        G = -(-M // L)
        pad = np.r_[np.arange(M), np.full(G * L - M, M - 1)]  # pad the last group with copies

        def lane_major(a: NDArray[np.float64]) -> NDArray[np.float64]:  # (M, k) -> (G, k*L)
            b = a[pad].reshape(G, L, -1)
            return np.ascontiguousarray(b.transpose(0, 2, 1).reshape(G, -1))

        out = np.empty((G, L, n_t, rec.size))
        gstats = np.zeros((G, 5))
        start = time.perf_counter()
        _dop853_lanes_batch(lane_major(inv_delta), lane_major(klin_m), lane_major(sc),
                            np.ascontiguousarray(ex[pad].reshape(G, L, N_EXC)), float(t_grid[-1]),
                            solver.dt_sample_s, n_t, solver.rtol, lane_major(atol), float(solver.max_step_s),
                            int(max_steps), _A, _B, _C, _E3, _E5, _D, rec, out, gstats, L)
        wall = time.perf_counter() - start
        out_v = out.reshape(G * L, n_t, rec.size)[:M]
        stats = gstats[np.arange(M) // L]  # a chain reports its group's steps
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
