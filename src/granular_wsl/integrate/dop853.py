"""DOP853 for Eq. (4) with the boundary equations (6a)/(6b), compiled with numba:
``dop853-numba``, one chain (:func:`run`) or many in one call (:func:`simulate_batch`: groups of
L chains in lock step, ``numba.prange`` over the groups).

Layout. One kernel, :func:`_dop853`, integrates L chains at once on flat lane-major arrays
(index i*L + l: state component i of chain l); L = 1 is the single-chain path. The stage sums,
the solution, the error estimates and the dense-output coefficients are the fused loops of the
generated module ``_dop853_stages`` (``dop853_codegen``: SciPy's tableau as literals); the
right-hand side and the drives are those of ``compiled``.

Algorithm. Dormand-Prince 8(5,3) with Hairer's 7th-order dense output, a transcription
of SciPy's ``DOP853`` (same Butcher tableau, imported from SciPy; same error norm
``|h| e5^2 / sqrt((e5^2 + 0.01 e3^2) n)``, same step-size control SAFETY = 0.9,
factor in [0.2, 10], same initial-step selection). Given the same right-hand side the two
paths therefore take the same steps; the tests check step counts and states against SciPy's
``DOP853`` on the Python right-hand side. Tolerances follow ``Solver``: atol is relative to the
drive amplitude A on displacements and to A*omega_max on velocities. Compiled with
``fastmath={"contract"}`` (FMA fusion only): the results differ from SciPy's by that rounding,
the steps taken are still SciPy's (tested).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, drive_max_frequency_hz
from ..physics.motion import Model, velocity_scale
from . import tableau
from ._dop853_stages import (
    dense_coefficients,
    error_estimates,
    stage_state,
    step_solution,
)
from .base import Simulation, SimulationError, Solver, atol_vector, sample_grid
from .compiled import (
    MAX_STEPS,
    N_EXC,
    N_SCALARS,
    NON_FINITE,
    OK,
    P_F0M,
    P_HERTZ,
    P_INVDA,
    P_INVDE,
    STATUS_TEXT,
    TOO_SMALL_STEP,
    chain_params,
    excitation_params,
    finish_run,
    rhs_any,
)
from .tableau import N_STAGES, N_STAGES_EXTENDED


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
    rhs_any(t, y, K[0], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
    n_rhs = 1
    # Initial step: SciPy's select_initial_step (Hairer-Norsett-Wanner II.4, order 7). From
    # y0 = 0 its d0 vanishes, so h0 = 1e-6 and the scale is atol; per chain, smallest of the group.
    h0 = min(1e-6, t_end)
    for q in range(nL):
        ytmp[q] = h0 * K[0, q]
    rhs_any(t + h0, ytmp, err5, f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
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
                rhs_any(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
            step_solution(y, K, h, y_new)
            rhs_any(t + h, y_new, K[N_STAGES], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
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
                rhs_any(t + C[s] * h, ytmp, K[s], f_sc, fa, fe, inv_delta, klin_m, sc, ex, L)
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
# Python side
# ----------------------------------------------------------------------------------------------
_WARM = False
_DEST1 = np.zeros(1, dtype=np.int64)  # one chain writes row 0


def _ensure_compiled() -> None:
    """Compile (or load from the cache) the single-chain kernel on a 2-particle toy problem, so
    that ``Simulation.wall_time_s`` measures integration only (loading takes ~0.8 s warm)."""
    global _WARM
    if _WARM:
        return
    sc = np.zeros(N_SCALARS)
    sc[P_F0M] = sc[P_INVDA] = sc[P_INVDE] = sc[P_HERTZ] = 1.0
    out = np.empty((1, 3, 2))
    _dop853(np.ones(1), np.ones(1), sc, np.array([[1.0, 0.0, 1.0, 1.0, 1.0, 0.0]]), 2e-6, 1e-6, 3, 1e-3,
            np.ones(4), math.inf, 1000, tableau.TABLEAU_C, np.arange(2, dtype=np.int64), out, out.copy(), _DEST1, 1)
    _WARM = True


def _check_out(a: NDArray[np.float64], shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64
            and a.flags.c_contiguous and a.flags.writeable):
        got = f"{type(a).__name__} {getattr(a, 'shape', '')} {getattr(a, 'dtype', '')}"
        raise ValueError(f"dop853-numba: out {name} must be a writeable C-contiguous float64 array of shape "
                         f"{shape} (samples, particles), got {got}. Fix: np.empty({shape})")
    return a


def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
        max_steps: int = 20_000_000,
        out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None) -> Simulation:
    """``dop853-numba``: compiled DOP853 solution of Eq. (4), (6a), (6b) from rest, sampled every
    ``dt_sample_s`` (called by ``integrate.simulate``, which checks the method and the stiffness).
    Raises SimulationError if the step size collapses, a state is non-finite or ``max_steps``
    is exceeded (a stiff problem: ``radau-numba``, or ``auto`` to route by the stiffness test).

    ``out``: optional (u, v) arrays of shape (n_samples, N), float64, C-contiguous, that the
    kernel writes into and the result holds (no new output memory: repeated calls then cost
    the same every time, instead of depending on whether the allocator hands out fresh pages,
    which must first be faulted in). The caller must not reuse them while it keeps the result.
    """
    n = chain.n_particles
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    inv_delta, klin_m, sc = chain_params(chain, model)
    atol = atol_vector(chain, exc, solver)
    ex = excitation_params(exc)
    rec = np.arange(n, dtype=np.int64)
    if out is None:
        out_u = np.empty((n_t, n))  # every row is written by the kernel when it returns OK
        out_v = np.empty((n_t, n))
    else:
        out_u, out_v = (_check_out(a, (n_t, n), name) for a, name in zip(out, ("u", "v")))
    t_end = float(t_grid[-1])
    _ensure_compiled()
    start = time.perf_counter()
    status, n_steps, n_rej, n_rhs, t_reached = _dop853(
        inv_delta, klin_m, sc, ex[None, :], t_end, solver.dt_sample_s, n_t, solver.rtol, atol,
        float(solver.max_step_s), int(max_steps), tableau.TABLEAU_C, rec, out_u[None], out_v[None], _DEST1, 1)
    wall = time.perf_counter() - start
    return finish_run(chain, model, solver, t_grid, ex, out_u, out_v, status, n_steps, n_rhs, t_reached, wall,
                      {"n_rejected": int(n_rej)}, hint="; for stiff cases use method 'radau-numba' or 'Radau' "
                      "(method 'auto' routes automatically)")


@dataclass
class BatchResult:
    """Velocities of M chains on the common grid t: v[m, i, k] of particle ``record[k]``.

    ``integrate.simulate_batch`` fills the per-chain record (``run_batch`` leaves it empty): the
    method, rtol, atol and routing of the run that produced each row, its error estimate (as
    ``Simulation.error_estimate``) and how it was made, refinements and open-contact fraction;
    its ``wall_time_s`` is that of every batch the call integrated (runs, refinements, companions)."""

    t: NDArray[np.float64]
    v: NDArray[np.float64]  # (M, n_t, n_record) m/s
    record: NDArray[np.int64]
    n_steps: NDArray[np.int64]
    n_rejected: NDArray[np.int64]
    n_rhs: NDArray[np.int64]
    wall_time_s: float
    n_threads: int
    method: tuple[str, ...] = ()
    rtol: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    atol: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    routing: tuple[str, ...] = ()
    error_estimate: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    error_method: tuple[str, ...] = ()
    max_rel_error: float | None = None
    n_refinements: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    open_contact_fraction: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))


def run_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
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
                         f"got {solver.method!r} (stiff chains: integrate.simulate per chain with 'radau-numba', or solver.method 'auto')")
    M = len(chains)
    if M == 0 or len(excitations) != M:
        raise ValueError(f"simulate_batch needs as many excitations as chains (>0), got {M} chains "
                         f"and {len(excitations)} excitations")
    n = chains[0].n_particles
    for c in chains:
        if c.n_particles != n:
            raise ValueError(f"simulate_batch: chain {c.name!r} has {c.n_particles} particles, the first "
                             f"has {n}; batch chains of equal length")
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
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
                   int(max_steps), tableau.TABLEAU_C, rec, out, dest, gstats, L)
    wall = time.perf_counter() - start
    out_v = out
    group_of = np.empty(M, dtype=np.int64)
    group_of[order] = np.arange(M) // L
    stats = gstats[group_of]  # a chain reports its group's steps (its own when L = 1)
    bad = np.flatnonzero(stats[:, 0] != OK)
    if bad.size:
        m = int(bad[0])
        raise SimulationError(f"batch chain {m} ({chains[m].name!r}): {STATUS_TEXT[int(stats[m, 0])]} at "
                              f"t = {stats[m, 4]:.6g} s")
    return BatchResult(t=t_grid, v=out_v, record=rec, n_steps=stats[:, 1].astype(np.int64),
                       n_rejected=stats[:, 2].astype(np.int64), n_rhs=stats[:, 3].astype(np.int64),
                       wall_time_s=wall, n_threads=int(nb.get_num_threads()))

