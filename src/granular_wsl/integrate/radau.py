"""Compiled Radau IIA (order 5) for Eq. (4) with (6a)/(6b): the stiff path ``radau-numba``.

A port of SciPy's ``Radau`` (``scipy/integrate/_ivp/radau.py``, Hairer & Wanner, Solving ODEs II,
Sec. IV.8): the same collocation nodes, transformation matrices, simplified Newton iteration
(at most 6 iterations, SciPy's convergence-rate tests and tolerance
``max(10 eps / rtol, min(0.03, sqrt(rtol)))``), embedded third-order error estimate, step-size
prediction (Gustafsson), Jacobian-reuse rules and cubic collocation dense output. Given the
same right-hand side it takes SciPy's steps; the tests compare steps and states with SciPy's
``Radau`` on the Python right-hand side.

The linear algebra (every Newton system M I - J solved as one tridiagonal system in O(N)) is
``_radau_linear``.
"""
from __future__ import annotations

import math
import time

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation
from ..physics.motion import Model, wall_force
from ._radau_linear import tangent, thomas_factor, thomas_solve
from .base import Simulation, SimulationError, Solver, atol_vector, sample_grid
from .compiled import (
    BAD_EXCITATION,
    MAX_STEPS,
    NON_FINITE,
    OK,
    P_DAMP,
    STATUS_TEXT,
    TOO_SMALL_STEP,
    chain_params,
    rhs,
)
from .drive import EX_V1, drive_u0, excitation_params, kind_known, u0_compiled

S6 = 6 ** 0.5
C = np.array([(4 - S6) / 10, (4 + S6) / 10, 1.0])
E = np.array([-13 - 7 * S6, -13 + 7 * S6, -1.0]) / 3
MU_REAL = 3 + 3 ** (2 / 3) - 3 ** (1 / 3)
MU_COMPLEX = (3 + 0.5 * (3 ** (1 / 3) - 3 ** (2 / 3))) - 0.5j * (3 ** (5 / 6) + 3 ** (7 / 6))
T = np.array([[0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
              [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
              [1.0, 1.0, 0.0]])
TI = np.array([[4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
               [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
               [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
P = np.array([[13 / 3 + 7 * S6 / 3, -23 / 3 - 22 * S6 / 3, 10 / 3 + 5 * S6],
              [13 / 3 - 7 * S6 / 3, -23 / 3 + 22 * S6 / 3, 10 / 3 - 5 * S6],
              [1 / 3, -8 / 3, 10 / 3]])
NEWTON_MAXITER = 6
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = float(np.finfo(float).eps)



def _check_tableau() -> None:
    """SciPy's constants, so that the port cannot drift from its source."""
    from scipy.integrate._ivp import radau as sr

    for name in ("C", "E", "T", "TI", "P"):
        assert np.array_equal(globals()[name], getattr(sr, name)), name
    assert MU_REAL == sr.MU_REAL and MU_COMPLEX == sr.MU_COMPLEX and NEWTON_MAXITER == sr.NEWTON_MAXITER


@nb.njit(cache=True, error_model="numpy")
def _rms(x, scale):
    s = 0.0
    for i in range(x.size):
        q = x[i] / scale[i]
        s += q * q
    return math.sqrt(s / x.size)


@nb.njit(cache=True, error_model="numpy")
def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    """SciPy's predict_factor; NaN stands for SciPy's None."""
    if math.isnan(error_norm_old) or math.isnan(h_abs_old) or error_norm == 0.0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0.0:
        return math.inf
    return min(1.0, multiplier) * error_norm ** -0.25


# ----------------------------------------------------------------------------------------------
# The integrator
# ----------------------------------------------------------------------------------------------
@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _radau(inv_delta, klin_m, sc, ex, t_end, dt_sample, n_t, rtol, atol, max_step, max_steps,
           C, E, T, TI, P, mu_real, mu_complex, out_u, out_v):
    """Radau IIA from y(0) (0 but particle 1's velocity, ex[EX_V1]) at t = 0 to t_end; u, v of
    every particle on the grid.

    Returns (status, n_steps, n_rejected, n_rhs, n_jac, n_lu, t_reached)."""
    if not kind_known(ex[0]):
        return BAD_EXCITATION, 0, 0, 0, 0, 0, 0.0
    n2 = atol.size
    n = n2 // 2
    damp = sc[P_DAMP]
    f_sc = np.empty(n - 1)
    y = np.zeros(n2)
    f = np.empty(n2)
    y_new = np.empty(n2)
    tmp = np.empty(n2)
    scale = np.empty(n2)
    Z = np.zeros((3, n2))
    W = np.zeros((3, n2))
    F = np.empty((3, n2))
    dW = np.empty((3, n2))
    Q = np.zeros((n2, 3))
    y_old = np.zeros(n2)
    fr = np.empty(n2)
    fc = np.empty(n2, dtype=np.complex128)
    zc = np.empty(n2, dtype=np.complex128)
    zr = np.empty(n2)
    err = np.empty(n2)
    kd = np.empty(n)
    ko = np.empty(max(n - 1, 1))
    piv_r = np.empty(n)
    low_r = np.empty(n)
    w_r = np.empty(n)
    piv_c = np.empty(n, dtype=np.complex128)
    low_c = np.empty(n, dtype=np.complex128)
    w_c = np.empty(n, dtype=np.complex128)
    y[n] = ex[EX_V1]
    moving = y[n] != 0.0
    for k in range(n):
        out_u[0, k] = y[k]
        out_v[0, k] = y[n + k]

    t = 0.0
    rhs(t, y, f, f_sc, inv_delta, klin_m, sc, ex)
    n_rhs = 1
    # SciPy's select_initial_step with the error estimator's order 3 (y(0) = 0: h0 = 1e-6)
    for i in range(n2):
        scale[i] = atol[i] + abs(y[i]) * rtol if moving else atol[i]
    h0 = 1e-6
    if moving:
        d0 = _rms(y, scale)
        d1 = _rms(f, scale)
        if not (d0 < 1e-5 or d1 < 1e-5):
            h0 = 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for i in range(n2):
        tmp[i] = y[i] + h0 * f[i] if moving else h0 * f[i]
    rhs(t + h0, tmp, err, f_sc, inv_delta, klin_m, sc, ex)
    n_rhs += 1
    d1 = _rms(f, scale)
    for i in range(n2):
        err[i] = err[i] - f[i]
    d2 = _rms(err, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.25
    h_abs_state = min(100 * h0, h1, t_end, max_step)
    h_abs_old_state = math.nan
    error_norm_old_state = math.nan
    newton_tol = max(10 * EPS / rtol, min(0.03, rtol ** 0.5))

    tangent(y[:n], drive_u0(t, ex), inv_delta, klin_m, sc, kd, ko)
    n_jac = 1
    current_jac = True
    lu_valid = False
    n_lu = 0
    have_sol = False
    t_old = 0.0
    h_sol = 1.0
    n_steps = 0
    n_rej = 0
    i_grid = 1
    while t < t_end:
        if n_steps >= max_steps:
            return MAX_STEPS, n_steps, n_rej, n_rhs, n_jac, n_lu, t
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs_state > max_step:
            h_abs = max_step
            h_abs_old = math.nan
            error_norm_old = math.nan
        elif h_abs_state < min_step:
            h_abs = min_step
            h_abs_old = math.nan
            error_norm_old = math.nan
        else:
            h_abs = h_abs_state
            h_abs_old = h_abs_old_state
            error_norm_old = error_norm_old_state
        rejected = False
        accepted = False
        n_iter = 0
        rate = math.nan
        error_norm = 0.0
        safety = 1.0
        h = 0.0
        t_new = t
        while not accepted:
            if h_abs < min_step:
                return TOO_SMALL_STEP, n_steps, n_rej, n_rhs, n_jac, n_lu, t
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            # initial guess Z0 from the previous step's collocation polynomial (zero at first)
            for s in range(3):
                if have_sol:
                    x = (t + h * C[s] - t_old) / h_sol
                    p1 = x
                    p2 = x * x
                    p3 = p2 * x
                    for i in range(n2):
                        Z[s, i] = y_old[i] + Q[i, 0] * p1 + Q[i, 1] * p2 + Q[i, 2] * p3 - y[i]
                else:
                    for i in range(n2):
                        Z[s, i] = 0.0
            for i in range(n2):
                scale[i] = atol[i] + abs(y[i]) * rtol
            converged = False
            while not converged:
                if not lu_valid:
                    thomas_factor(kd, ko, mu_real / h, damp, piv_r, low_r)
                    thomas_factor(kd, ko, mu_complex / h, damp, piv_c, low_c)
                    n_lu += 2
                    lu_valid = True
                # ---- simplified Newton iteration (SciPy solve_collocation_system) ----
                Mr = mu_real / h
                Mc = mu_complex / h
                for s in range(3):
                    for i in range(n2):
                        W[s, i] = TI[s, 0] * Z[0, i] + TI[s, 1] * Z[1, i] + TI[s, 2] * Z[2, i]
                dW_norm_old = math.nan
                rate = math.nan
                converged = False
                k = 0
                for k in range(NEWTON_MAXITER):
                    finite = True
                    for s in range(3):
                        for i in range(n2):
                            tmp[i] = y[i] + Z[s, i]
                        rhs(t + h * C[s], tmp, F[s], f_sc, inv_delta, klin_m, sc, ex)
                        for i in range(n2):
                            if not math.isfinite(F[s, i]):
                                finite = False
                    n_rhs += 3
                    if not finite:
                        break
                    for i in range(n2):
                        fr[i] = F[0, i] * TI[0, 0] + F[1, i] * TI[0, 1] + F[2, i] * TI[0, 2] - Mr * W[0, i]
                        fc[i] = (F[0, i] * (TI[1, 0] + 1j * TI[2, 0]) + F[1, i] * (TI[1, 1] + 1j * TI[2, 1])
                                 + F[2, i] * (TI[1, 2] + 1j * TI[2, 2])) - Mc * (W[1, i] + 1j * W[2, i])
                    thomas_solve(ko, Mr, damp, piv_r, low_r, fr, zr, w_r)
                    thomas_solve(ko, Mc, damp, piv_c, low_c, fc, zc, w_c)
                    ss = 0.0
                    for i in range(n2):
                        dW[0, i] = zr[i]
                        dW[1, i] = zc[i].real
                        dW[2, i] = zc[i].imag
                        for s in range(3):
                            q = dW[s, i] / scale[i]
                            ss += q * q
                    dW_norm = math.sqrt(ss / (3 * n2))
                    if not math.isnan(dW_norm_old):
                        rate = dW_norm / dW_norm_old
                    if not math.isnan(rate) and (rate >= 1 or rate ** (NEWTON_MAXITER - k) / (1 - rate) * dW_norm > newton_tol):
                        break
                    for s in range(3):
                        for i in range(n2):
                            W[s, i] += dW[s, i]
                    for s in range(3):
                        for i in range(n2):
                            Z[s, i] = T[s, 0] * W[0, i] + T[s, 1] * W[1, i] + T[s, 2] * W[2, i]
                    if dW_norm == 0 or (not math.isnan(rate) and rate / (1 - rate) * dW_norm < newton_tol):
                        converged = True
                        break
                    dW_norm_old = dW_norm
                n_iter = k + 1
                if not converged:
                    if current_jac:
                        break
                    tangent(y[:n], drive_u0(t, ex), inv_delta, klin_m, sc, kd, ko)
                    n_jac += 1
                    current_jac = True
                    lu_valid = False
            if not converged:
                h_abs *= 0.5
                lu_valid = False
                continue
            # ---- error estimate (embedded formula) ----
            for i in range(n2):
                y_new[i] = y[i] + Z[2, i]
                tmp[i] = f[i] + (Z[0, i] * E[0] + Z[1, i] * E[1] + Z[2, i] * E[2]) / h
            thomas_solve(ko, mu_real / h, damp, piv_r, low_r, tmp, err, w_r)
            for i in range(n2):
                scale[i] = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
            error_norm = _rms(err, scale)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1:
                for i in range(n2):
                    fr[i] = y[i] + err[i]
                rhs(t, fr, zr, f_sc, inv_delta, klin_m, sc, ex)
                n_rhs += 1
                for i in range(n2):
                    tmp[i] = zr[i] + (Z[0, i] * E[0] + Z[1, i] * E[1] + Z[2, i] * E[2]) / h
                thomas_solve(ko, mu_real / h, damp, piv_r, low_r, tmp, err, w_r)
                error_norm = _rms(err, scale)
            if not math.isfinite(error_norm):
                return NON_FINITE, n_steps, n_rej, n_rhs, n_jac, n_lu, t
            if error_norm > 1:
                factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                h_abs *= max(MIN_FACTOR, safety * factor)
                lu_valid = False
                rejected = True
                n_rej += 1
            else:
                accepted = True
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
        factor = min(MAX_FACTOR, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            lu_valid = False
        rhs(t_new, y_new, f, f_sc, inv_delta, klin_m, sc, ex)
        n_rhs += 1
        if recompute_jac:
            tangent(y_new[:n], drive_u0(t_new, ex), inv_delta, klin_m, sc, kd, ko)
            n_jac += 1
            current_jac = True
        else:
            current_jac = False
        h_abs_old_state = h_abs_state
        error_norm_old_state = error_norm
        h_abs_state = h_abs * factor
        n_steps += 1
        # ---- dense output: Q = Z^T P, y(t) = y_old + Q [x, x^2, x^3], x = (t - t_old)/h ----
        for i in range(n2):
            y_old[i] = y[i]
            for r in range(3):
                Q[i, r] = Z[0, i] * P[0, r] + Z[1, i] * P[1, r] + Z[2, i] * P[2, r]
        t_old = t
        h_sol = h
        have_sol = True
        while i_grid < n_t and i_grid * dt_sample <= t_new:
            x = (i_grid * dt_sample - t_old) / h_sol
            p2 = x * x
            p3 = p2 * x
            for k2 in range(n):
                out_u[i_grid, k2] = y_old[k2] + Q[k2, 0] * x + Q[k2, 1] * p2 + Q[k2, 2] * p3
                out_v[i_grid, k2] = y_old[n + k2] + Q[n + k2, 0] * x + Q[n + k2, 1] * p2 + Q[n + k2, 2] * p3
            i_grid += 1
        t = t_new
        for i in range(n2):
            y[i] = y_new[i]
    return OK, n_steps, n_rej, n_rhs, n_jac, n_lu, t


def _simulation(chain: Chain, model: Model, solver: Solver, t_grid: NDArray[np.float64], ex: NDArray[np.float64],
               out_u: NDArray[np.float64], out_v: NDArray[np.float64], status: int, n_steps: int, n_rhs: int,
               t_reached: float, wall: float, extra: dict, hint: str = "") -> Simulation:
    """A compiled kernel's outputs as a ``Simulation``: SimulationError for a failed status or a
    non-finite sample (nothing is returned then), else the drive record the kernel saw and the
    wall force."""
    if status != OK:
        raise SimulationError(f"{solver.method}: {STATUS_TEXT[status]} at t = {t_reached:.6g} s "
                              f"after {n_steps} steps (chain {chain.name!r}){hint}")
    if not (np.all(np.isfinite(out_u)) and np.all(np.isfinite(out_v))):
        raise SimulationError(f"{solver.method}: non-finite sampled values (chain {chain.name!r})")
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=u0_compiled(t_grid, ex),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=solver.method,
                      rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps), n_rhs=int(n_rhs),
                      wall_time_s=wall, extra=extra)


def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
        max_steps: int = 20_000_000) -> Simulation:
    """``radau-numba``: compiled Radau IIA solution of Eq. (4), (6a), (6b) from
    ``physics.motion.initial_state``, sampled every ``dt_sample_s`` (called by
    ``integrate.simulate``). Raises SimulationError if the step size collapses, a state is
    non-finite or ``max_steps`` is exceeded."""
    n = chain.n_particles
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    inv_delta, klin_m, sc = chain_params(chain, model)
    atol = atol_vector(chain, exc, solver)
    ex = excitation_params(exc)
    out_u = np.empty((n_t, n))
    out_v = np.empty((n_t, n))
    start = time.perf_counter()
    status, n_steps, n_rej, n_rhs, n_jac, n_lu, t_reached = _radau(
        inv_delta, klin_m, sc, ex, float(t_grid[-1]), solver.dt_sample_s, n_t, solver.rtol, atol,
        float(solver.max_step_s), int(max_steps), C, E, T, TI, P, MU_REAL, MU_COMPLEX, out_u, out_v)
    wall = time.perf_counter() - start
    return _simulation(chain, model, solver, t_grid, ex, out_u, out_v, status, n_steps, n_rhs, t_reached, wall,
                       {"n_rejected": int(n_rej), "n_jac": int(n_jac), "n_lu": int(n_lu)})
