"""DOP853 for Eq. (4) with the boundary equations (6a)/(6b), compiled with numba:
``dop853-numba``, one chain (:func:`run`) or many in one call (:func:`run_batch`: groups of
L chains in lock step, ``numba.prange`` over the groups).

Layout. One kernel integrates L chains at once on lane-major vectors (index i*L + l: state
component i of chain l); L = 1 is the single-chain path. The kernel is compiled for its chain
lane count L and, for the lengths :func:`specialise_kernels` names, for its chain length N (a
closure over the numbers, compiled and cached by numba once per L or per (N, L); see
:func:`kernel`), so that every lane loop, and in a specialised kernel every loop, runs over a
known number of components. Everything
the loops touch lives in the rows of one workspace matrix (the stages, the state, the
parameters, the drive values), so LLVM vectorises them without run-time alias checks or
remainder loops. The stage sums, the solution, the error estimates and the dense-output
coefficients are the generated loops of ``_dop853_stages`` (``dop853_codegen``: SciPy's tableau
as literals). The drive is evaluated once per step for all its stage times and lanes at once
(``compiled.drive_points``), the right-hand side reads it from the workspace.

Algorithm. Dormand-Prince 8(5,3) with Hairer's 7th-order dense output, a transcription
of SciPy's ``DOP853`` (same Butcher tableau, imported from SciPy; same error norm
``|h| e5^2 / sqrt((e5^2 + 0.01 e3^2) n)``, same step-size control SAFETY = 0.9,
factor in [0.2, 10], same initial-step selection). Given the same right-hand side the two
paths therefore take the same steps; the tests check step counts and states against SciPy's
``DOP853`` on the Python right-hand side. Tolerances follow ``Solver``: atol is relative to the
drive amplitude A on displacements and to A*omega_max on velocities. Compiled with
``fastmath={"contract"}`` (FMA fusion only): the results differ from SciPy's by that rounding,
the steps taken are still SciPy's (tested).

Output. On every grid point the kernel interpolates the state components the output needs
into a contiguous buffer, checks them finite (a non-finite sample stops the run with status
NON_FINITE) and copies them into the caller's rows: the saved particles' u and v
(``integrate.Save``: particles, variables, every k-th sample), the last particle's u (the wall
force) and, on request, the energy of every particle (:func:`particle_energy`). With a Hertz
contact law it also counts the (sample, contact) pairs with an open contact on the full grid
(``extra["contacts_open_fraction"]``). A single-chain run writes into output arrays it reuses
across calls of the same shape unless a returned ``Simulation`` still holds them
(:class:`_OutputPool`).
"""
from __future__ import annotations

import math
import os
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cache
from typing import Callable, Iterable, Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, drive_max_frequency_hz
from ..physics.motion import Model, wall_force
from ._dop853_stages import (
    LANE_WIDTH_MIN,
    N_ROWS,
    ROW_E3,
    ROW_E5,
    ROW_F,
    ROW_TMP,
    ROW_Y,
    ROW_YNEW,
    STAGE_C,
    dense_coefficients,
    error_estimates,
    row_width,
    stage_state,
    step_solution,
)
from .base import Save, Simulation, SimulationError, Solver, atol_vector, sample_grid
from .compiled import (
    BAD_EXCITATION,
    KIND_CHIRP,
    KIND_GMSP,
    MAX_STEPS,
    N_EXC,
    N_SCALARS,
    NON_FINITE,
    OK,
    P_DAMP,
    P_EA,
    P_EE,
    P_F0M,
    P_HERTZ,
    P_INVDA,
    P_INVDE,
    P_KAM,
    P_KEM,
    P_MASS,
    STATUS_TEXT,
    TOO_SMALL_STEP,
    X_SERIES,
    chain_params,
    drive_points,
    excitation_params,
    g_exact,
    g_series,
    hertz_potential,
    spring_potential,
    u0_compiled,
)
from .stiffness import cached_velocity_scale, chain_key, memo
from .tableau import N_STAGES, N_STAGES_EXTENDED

# ----------------------------------------------------------------------------------------------
# Workspace rows beyond those of the generated stage sums (0 .. N_ROWS - 1); row r of the flat
# workspace is w[r * width:(r + 1) * width], width = row_width(N, L). The stages are rows of K. The parameter rows
# R_ATOL .. R_LANE are copied from the packed parameters (:func:`pack_parameters`), in order.
# ----------------------------------------------------------------------------------------------
R_ATOL = N_ROWS  # absolute tolerance per state component (index i*L + l)
R_INVD = N_ROWS + 1  # 1/delta_j per contact slot (j*L + l)
R_KLIN = N_ROWS + 2  # k_j/m per contact slot (linear contact law)
R_F0C = N_ROWS + 3  # F0/m per contact slot
R_DELTA = N_ROWS + 4  # delta_j per contact slot (an open contact: (u_j - u_{j+1}) / delta_j <= -1)
R_ECON = N_ROWS + 5  # F0 delta_j (k_j if linear) per contact slot: the contact's energy scale
R_DAMP = N_ROWS + 6  # 1/tau per particle slot (i*L + l)
R_LANE = N_ROWS + 7  # per-lane scalars, p*L + l for p of compiled.P_*
N_PAR = R_LANE + 1 - R_ATOL  # rows of the packed parameters
R_EXC = R_LANE + 1  # N_EXC rows: component k of the excitation vector of drive point s*L + l
R_FORCE = R_EXC + N_EXC  # dynamic contact forces / m per contact slot
R_TS = R_FORCE + 1  # time of drive point s*L + l (s: stage 0..15)
R_AMP = R_FORCE + 2  # drive amplitude at that time
R_SIN = R_FORCE + 3  # sine of the drive's phase at that time: u0 = amplitude * sine
R_Q5 = R_FORCE + 4  # error estimates over their scale, per state component
R_Q3 = R_FORCE + 5
R_ACC = R_FORCE + 6  # per-lane sums of the error norm: e5 (l), e3 (L + l), y_new (2L + l); the
#                      right-hand side's drive u0 (3L + l) and end-spring forces (4L + l, 5L + l)
R_BUF = R_FORCE + 7  # the interpolated state on a grid point
R_SCR = R_FORCE + 8  # the drive's scratch
W_ROWS = R_FORCE + 9
N_POINTS = N_STAGES_EXTENDED  # drive points per lane: the 16 stage times
assert 2 * N_POINTS <= LANE_WIDTH_MIN and N_SCALARS <= LANE_WIDTH_MIN and 6 <= LANE_WIDTH_MIN


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _rhs(K, s, w, hertz, N, L):
    """K[s] = F(t, row ROW_TMP) for L chains of N particles (Eq. 4 with 6a/6b), the drive u0 of
    lane l at w[R_ACC row + 3L + l]. The arithmetic of ``compiled.rhs`` component by component,
    in its order (the end-spring forces rounded before they enter the velocity equations, as
    there; the series / exact switch of the Hertz force is taken per group of lanes; tested bit
    for bit)."""
    width = row_width(N, L)
    NL = N * L
    NC = (N - 1) * L
    y = ROW_TMP * width
    dy = K[s * width:(s + 1) * width]  # a view: offsets a loop can prove >= 0 (numba's negative-index
    #                                    wrap-around code would otherwise stop the vectorisation)
    INVD = R_INVD * width
    KLIN = R_KLIN * width
    F0C = R_F0C * width
    DAMP = R_DAMP * width
    LANE = R_LANE * width
    FORCE = R_FORCE * width
    U0 = R_ACC * width + 3 * L
    FA = U0 + L  # the end-spring forces of each lane
    FE = U0 + 2 * L
    if hertz:
        # series form unless some contact is far from the static state (then the exact form for
        # the whole group), in one pass: the count of far contacts vectorises, a max does not
        n_far = 0
        for q in range(NC):
            x = (w[y + q] - w[y + q + L]) * w[INVD + q]
            n_far += abs(x) >= X_SERIES
            w[FORCE + q] = w[F0C + q] * g_series(x)
        if n_far > 0:
            for q in range(NC):
                w[FORCE + q] = w[F0C + q] * g_exact((w[y + q] - w[y + q + L]) * w[INVD + q])
        for l in range(L):  # actuator (6a) and wall (6b) springs, one-sided
            xa = (w[U0 + l] - w[y + l]) * w[LANE + P_INVDA * L + l]
            if xa < -1.0:
                xa = -1.0
            xe = w[y + NC + l] * w[LANE + P_INVDE * L + l]
            if xe < -1.0:
                xe = -1.0
            w[FA + l] = w[LANE + P_F0M * L + l] * xa
            w[FE + l] = w[LANE + P_F0M * L + l] * xe
    else:
        for q in range(NC):
            w[FORCE + q] = w[KLIN + q] * (w[y + q] - w[y + q + L])
        for l in range(L):
            w[FA + l] = w[LANE + P_KAM * L + l] * (w[U0 + l] - w[y + l])
            w[FE + l] = w[LANE + P_KEM * L + l] * w[y + NC + l]
    for q in range(NL):
        dy[q] = w[y + NL + q]
    for l in range(L):
        dy[NL + l] = w[FA + l] - w[FORCE + l] - w[DAMP + l] * w[y + NL + l]
    for q in range(L, NC):
        dy[NL + q] = w[FORCE + q - L] - w[FORCE + q] - w[DAMP + q] * w[y + NL + q]
    for l in range(L):
        q = NC + l
        dy[NL + q] = w[FORCE + q - L] - w[FE + l] - w[DAMP + q] * w[y + NL + q]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _set_drive(w, s, N, L):
    """u0 of drive point s (stage s) as the right-hand side's drive: amplitude times
    sine rounded on its own, as ``compiled.drive_u0`` gives it to ``compiled.rhs`` (the + 0.0 keeps
    the product out of the FMA that u0 - u_1 would otherwise fuse it into)."""
    width = row_width(N, L)
    amp = w[R_AMP * width + s * L:R_AMP * width + (s + 1) * L]
    sine = w[R_SIN * width + s * L:R_SIN * width + (s + 1) * L]
    for l in range(L):
        w[R_ACC * width + 3 * L + l] = amp[l] * sine[l] + 0.0


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _rhs_at(K, s, w, hertz, N, L):
    """K[s] = F(t + c_s h, row ROW_TMP): the right-hand side with the drive of stage s."""
    _set_drive(w, s, N, L)
    _rhs(K, s, w, hertz, N, L)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _drive(w, s0, s1, any_chirp, any_gmsp, N, L):
    """The drive of every lane at the drive points s0 <= s < s1 (times in row R_TS): amplitudes into
    row R_AMP, sines of the phase into row R_SIN."""
    width = row_width(N, L)

    def row(r, k=0):  # the points' entries of row r (+ k rows) as a view (see _rhs)
        return w[(r + k) * width + s0 * L:(r + k) * width + s1 * L]
    drive_points(row(R_TS), row(R_AMP), row(R_SIN), row(R_EXC), row(R_EXC, 1), row(R_EXC, 2), row(R_EXC, 3),
                 row(R_EXC, 4), row(R_EXC, 5), any_chirp, any_gmsp, w[R_SCR * width:(R_SCR + 1) * width])


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _energy(w, l, hertz, u0, out, row, j, N, L):
    """Energy of every particle of lane l in the interpolated state (row R_BUF; the actuator at
    u0) into out[row, j, :], J: m v_i^2 / 2, half the potential of each of its contacts and the
    whole of its end spring; the sum is ``physics.energy.energy``."""
    width = row_width(N, L)
    NL = N * L
    BUF = R_BUF * width
    ECON = R_ECON * width
    DELTA = R_DELTA * width
    LANE = R_LANE * width
    m = w[LANE + P_MASS * L + l]
    for i in range(N):
        v = w[BUF + NL + i * L + l]
        out[row, j, i] = 0.5 * m * v * v
    for jc in range(N - 1):
        q = jc * L + l
        du = w[BUF + q] - w[BUF + q + L]
        if hertz:
            p = w[ECON + q] * hertz_potential(du / w[DELTA + q])
        else:
            p = 0.5 * w[ECON + q] * du * du
        out[row, j, jc] += 0.5 * p
        out[row, j, jc + 1] += 0.5 * p
    ua = u0 - w[BUF + l]
    ue = w[BUF + (N - 1) * L + l]
    if hertz:
        out[row, j, 0] += w[LANE + P_EA * L + l] * spring_potential(ua * w[LANE + P_INVDA * L + l])
        out[row, j, N - 1] += w[LANE + P_EE * L + l] * spring_potential(ue * w[LANE + P_INVDE * L + l])
    else:
        out[row, j, 0] += 0.5 * w[LANE + P_EA * L + l] * ua * ua
        out[row, j, N - 1] += 0.5 * w[LANE + P_EE * L + l] * ue * ue


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _open_contacts(w, N, L):
    """How many contacts of the interpolated state (row R_BUF) are open, (u_j - u_{j+1}) / delta_j
    <= -1 (as ``physics.motion.contacts_open_fraction``): the quotients only when a cheap
    multiplication by 1/delta_j finds a contact near it (below -1/2)."""
    width = row_width(N, L)
    BUF = R_BUF * width
    NC = (N - 1) * L
    near = 0
    for q in range(NC):
        near += (w[BUF + q] - w[BUF + q + L]) * w[R_INVD * width + q] < -0.5
    n_open = 0
    if near > 0:
        for q in range(NC):
            n_open += (w[BUF + q] - w[BUF + q + L]) / w[R_DELTA * width + q] <= -1.0
    return n_open


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def _copy_row(out, lanes, rec, first, L):
    """out[k] = lanes[rec[k] * L]: one lane's particles of the interpolated u or v (``lanes``
    starts at the lane's particle 0) into its output row; a plain (strided) copy when rec is a
    range starting at ``first`` >= 0."""
    if first >= 0:
        src = lanes[first * L:]
        for k in range(rec.size):
            out[k] = src[k * L]
    else:
        for k in range(rec.size):
            out[k] = lanes[rec[k] * L]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _first_of_range(rec):
    """rec[0] if the particles rec are consecutive (rec[0], rec[0] + 1, ...), else -1."""
    for k in range(rec.size):
        if rec[k] != rec[0] + k:
            return -1
    return rec[0] if rec.size else -1


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def interpolant(w, q, x, x1, F, Y, width):
    """Hairer's 7th-order dense output of component q at x = (t - t_n)/h (coefficients in the
    rows from w[F], the state at t_n from w[Y]): Horner form of SciPy's Dop853DenseOutput with
    its alternating factors x and 1 - x."""
    return ((((((w[F + 6 * width + q] * x + w[F + 5 * width + q]) * x1 + w[F + 4 * width + q]) * x
                + w[F + 3 * width + q]) * x1 + w[F + 2 * width + q]) * x + w[F + width + q]) * x1
            + w[F + q]) * x + w[Y + q]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _dop853(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
            out_u, out_v, out_w, out_e, u0_out, dest, count_open, N, L):
    """Integrate L chains of N particles from y = 0 at t = 0 to t_end (packed parameters ``par``,
    excitation vectors ``ex`` (L, N_EXC)); write the grid points 0, every, 2 every, ... < n_t of
    the output rows dest[l]: u of particles rec_u into out_u (rows, n_out, rec_u.size), v of
    rec_v into out_v, u of the last particle into out_w (rows, n_out) unless it has no columns,
    the energy of every particle into out_e (rows, n_out, N) unless it has none (with the drive
    u0_out (rows, n_out) on those points, ``compiled.u0_compiled``).
    ``count_open``: count the (sample, contact) pairs with an open Hertz contact on the full grid.
    L arrives as a literal (:func:`kernel`): this is compiled once per L, for every N.

    L = 1 is SciPy's DOP853 step by step. For L > 1 the chains share one step size, accepted
    only when *every* chain's own SciPy error norm is below 1, so each meets its tolerance.
    Returns (status, n_steps, n_rejected, n_rhs, t_reached, n_open).
    """
    width = row_width(N, L)
    NL = N * L  # displacement components; the velocities follow
    S = 2 * NL  # state components of the group
    NC = (N - 1) * L  # contact slots
    Y = ROW_Y * width
    YNEW = ROW_YNEW * width
    TMP = ROW_TMP * width
    E5 = ROW_E5 * width
    E3 = ROW_E3 * width
    F = ROW_F * width
    ATOL = R_ATOL * width
    DELTA = R_DELTA * width
    EXC = R_EXC * width
    TS = R_TS * width
    Q5 = R_Q5 * width
    Q3 = R_Q3 * width
    ACC = R_ACC * width
    BUF = R_BUF * width
    w = np.zeros(W_ROWS * width)
    K = np.zeros(N_STAGES_EXTENDED * width)
    for r in range(N_PAR):
        for q in range(width):
            w[ATOL + r * width + q] = par[r, q]
    n_chirp = 0
    n_gmsp = 0
    for l in range(L):
        kind = ex[l, 0]
        n_chirp += kind == KIND_CHIRP
        n_gmsp += kind == KIND_GMSP
        if kind != KIND_CHIRP and kind != KIND_GMSP:
            return BAD_EXCITATION, 0, 0, 0, 0.0, 0
        for s in range(N_POINTS):
            for k in range(N_EXC):
                w[EXC + k * width + s * L + l] = ex[l, k]
    any_chirp = n_chirp > 0  # (comparisons, so that no flag reaches a callee as a literal)
    any_gmsp = n_gmsp > 0
    hertz = w[(R_LANE * width) + P_HERTZ * L] != 0.0
    n_ru = rec_u.size
    n_rv = rec_v.size
    wall = out_w.shape[1] > 0
    with_energy = out_e.shape[2] > 0
    count_open = count_open and hertz
    # the output needs the velocities; the displacements too for u, the wall, the energy, the gaps
    velocities_only = not (n_ru > 0 or wall or with_energy or count_open)
    q0 = NL if velocities_only else 0
    u_first = _first_of_range(rec_u)
    v_first = _first_of_range(rec_v)
    for l in range(L):
        r0 = dest[l]
        for k in range(n_ru):
            out_u[r0, 0, k] = 0.0
        for k in range(n_rv):
            out_v[r0, 0, k] = 0.0
        if wall:
            out_w[r0, 0] = 0.0
    # stage 0 as a number (non-literal, so that the callees compile once per (N, L))
    stage0 = np.int64(0)
    if with_energy:  # y = 0 at t = 0, but the actuator may already be displaced
        for l in range(L):
            _energy(w, l, hertz, u0_out[dest[l], 0], out_e, dest[l], stage0, N, L)
    n_open = 0
    t = 0.0
    for l in range(L):
        w[TS + l] = t
    _drive(w, stage0, stage0 + 1, any_chirp, any_gmsp, N, L)
    _rhs_at(K, stage0, w, hertz, N, L)  # f(0, y = 0): row ROW_TMP is 0
    n_rhs = 1
    # Initial step: SciPy's select_initial_step (Hairer-Norsett-Wanner II.4, order 7). From
    # y0 = 0 its d0 vanishes, so h0 = 1e-6 and the scale is atol; per chain, smallest of the group.
    h0 = min(1e-6, t_end)
    for q in range(S):
        w[TMP + q] = h0 * K[q]
    for l in range(L):
        w[TS + l] = t + h0
    _drive(w, stage0, stage0 + 1, any_chirp, any_gmsp, N, L)
    _set_drive(w, stage0, N, L)
    stage1 = stage0 + 1  # K[1] as scratch (the first step writes it again)
    _rhs(K, stage1, w, hertz, N, L)  # f(h0, h0 f(0, 0))
    n_rhs += 1
    h_abs = min(100 * h0, t_end, max_step)
    for l in range(L):
        d1 = 0.0
        d2 = 0.0
        for i in range(2 * N):
            q = i * L + l
            d1 += (K[q] / w[ATOL + q]) ** 2
            d2 += ((K[width + q] - K[q]) / w[ATOL + q]) ** 2
        d1 = np.sqrt(d1 / (2 * N))
        d2 = np.sqrt(d2 / (2 * N)) / h0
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
            return MAX_STEPS, n_steps, n_rej, n_rhs, t, n_open
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return TOO_SMALL_STEP, n_steps, n_rej, n_rhs, t, n_open
            t_new = t + h_abs
            if t_new > t_end:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            # ---- the drive at the step's 15 stage times, every lane at once ----
            for s in range(1, N_STAGES_EXTENDED):
                ts = t + STAGE_C[s] * h
                for l in range(L):
                    w[TS + s * L + l] = ts
            _drive(w, stage0 + 1, stage0 + N_STAGES_EXTENDED, any_chirp, any_gmsp, N, L)
            # ---- one RK step (SciPy rk_step) ----
            for s in range(1, N_STAGES):
                stage_state(s, K, w, h, N, L)
                _rhs_at(K, s, w, hertz, N, L)
            step_solution(K, w, h, N, L)
            _rhs_at(K, stage0 + N_STAGES, w, hertz, N, L)  # c_12 = 1: at t + h
            n_rhs += N_STAGES
            # ---- error norm of each chain (SciPy DOP853._estimate_error_norm) ----
            error_estimates(K, w, N, L)
            for q in range(S):
                sc_q = w[ATOL + q] + max(abs(w[Y + q]), abs(w[YNEW + q])) * rtol
                w[Q5 + q] = w[E5 + q] / sc_q
                w[Q3 + q] = w[E3 + q] / sc_q
            for l in range(3 * L):
                w[ACC + l] = 0.0
            for i in range(2 * N):  # per-lane sums in SciPy's order (they vectorise over the lanes)
                for l in range(L):
                    q = i * L + l
                    w[ACC + l] += w[Q5 + q] * w[Q5 + q]
                    w[ACC + L + l] += w[Q3 + q] * w[Q3 + q]
                    w[ACC + 2 * L + l] += w[YNEW + q]
            ysum = 0.0
            for l in range(L):
                ysum += w[ACC + 2 * L + l]
            if not math.isfinite(ysum):
                return NON_FINITE, n_steps, n_rej, n_rhs, t, n_open
            err_norm = 0.0
            for l in range(L):
                e5 = w[ACC + l]
                e3 = w[ACC + L + l]
                if e5 != 0.0 or e3 != 0.0:
                    e = h_abs * e5 / np.sqrt((e5 + 0.01 * e3) * (2 * N))
                    if e > err_norm:
                        err_norm = e
            if not math.isfinite(err_norm):
                return NON_FINITE, n_steps, n_rej, n_rhs, t, n_open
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
        saved = False  # a kept grid point (every k-th) in (t, t_new]
        for jg in range(i_grid, j_end):
            if every == 1 or jg % every == 0:
                saved = True
                break
        if saved or (count_open and j_end > i_grid):
            for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
                stage_state(s, K, w, h, N, L)
                _rhs_at(K, s, w, hertz, N, L)
            n_rhs += N_STAGES_EXTENDED - N_STAGES - 1
            dense_coefficients(K, w, h, velocities_only, N, L)
            for jg in range(i_grid, j_end):
                keep = every == 1 or jg % every == 0
                x = (jg * dt_sample - t) / h
                x1 = 1.0 - x
                if keep:  # the state (or its velocities), checked finite, then the components asked for
                    n_bad = 0
                    for q in range(q0, S):
                        b = interpolant(w, q, x, x1, F, Y, width)
                        w[BUF + q] = b
                        n_bad += not math.isfinite(b)
                    if n_bad > 0:
                        return NON_FINITE, n_steps, n_rej, n_rhs, t, n_open
                else:  # a point only the count of open contacts needs: u alone
                    for q in range(NL):
                        w[BUF + q] = interpolant(w, q, x, x1, F, Y, width)
                if count_open:
                    n_open += _open_contacts(w, N, L)
                if not keep:
                    continue
                j = jg if every == 1 else jg // every
                for l in range(L):  # row copies, one chain's output row at a time
                    r0 = dest[l]
                    _copy_row(out_u[r0, j], w[BUF + l:BUF + NL], rec_u, u_first, L)
                    _copy_row(out_v[r0, j], w[BUF + NL + l:BUF + S], rec_v, v_first, L)
                    if wall:
                        out_w[r0, j] = w[BUF + NC + l]
                    if with_energy:
                        _energy(w, l, hertz, u0_out[r0, j], out_e, r0, j, N, L)
        i_grid = j_end
        t = t_new
        for q in range(S):
            w[Y + q] = w[YNEW + q]
            K[q] = K[N_STAGES * width + q]
    return OK, n_steps, n_rej, n_rhs, t, n_open


@cache
def _group_kernel(lanes: int) -> Callable:
    """The compiled DOP853 of one group of ``lanes`` chains: a wrapper whose closure holds the lane
    count only, so that it reaches :func:`_dop853` as a literal (numba literal dispatch) while the
    chain length N is an argument. numba compiles it once per L (lanes 1 and 16 in practice) for
    every chain length, every lane loop with a known length, and caches it on disk
    (``cache=True``; the cache key of a closure is its code and the integer it holds, the same in
    every process). It releases the GIL (``nogil``): :func:`run_batch` runs groups in threads."""
    L = int(lanes)

    @nb.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
    def dop853_group(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
                     out_u, out_v, out_w, out_e, u0_out, dest, count_open, N):
        """:func:`_dop853` of one group of L chains of N particles."""
        return _dop853(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
                       out_u, out_v, out_w, out_e, u0_out, dest, count_open, N, L)

    return dop853_group


@cache
def _specialised_kernel(n_particles: int, lanes: int) -> Callable:
    """The compiled DOP853 of one group of ``lanes`` chains of ``n_particles`` each, both numbers
    literals (the closure holds the two integers: numba compiles it once per (N, L) and caches it on
    disk): every loop runs over a known number of components at known offsets, which LLVM
    vectorises without run-time alias checks or remainder loops. Same arguments as
    :func:`_group_kernel`'s, the trailing N included (and ignored: it is the literal)."""
    N, L = int(n_particles), int(lanes)

    @nb.njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
    def dop853_chain(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
                     out_u, out_v, out_w, out_e, u0_out, dest, count_open, n):
        """:func:`_dop853` of one group of L chains of N particles, N and L literals."""
        return _dop853(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
                       out_u, out_v, out_w, out_e, u0_out, dest, count_open, N, L)

    return dop853_chain


#: environment variable naming the chain lengths whose kernels are specialised (:func:`kernel`)
SPECIALISE_ENV = "GRANULAR_WSL_SPECIALISE_N"


def _lengths_from(value: str | None) -> frozenset[int] | str:
    """The chain lengths of ``GRANULAR_WSL_SPECIALISE_N``: ``"all"``, or comma-separated integers
    (empty or unset: none)."""
    text = (value or "").strip().lower()
    if text == "all":
        return "all"
    if text in ("", "none"):
        return frozenset()
    try:
        lengths = frozenset(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        lengths = frozenset({-1})
    if any(n < 2 for n in lengths):
        raise ValueError(f"{SPECIALISE_ENV}={value!r}: expected 'all', 'none' or chain lengths >= 2 separated by "
                         f"commas (e.g. '21,42'); fix the environment variable or unset it")
    return lengths


_specialised_lengths: frozenset[int] | str = _lengths_from(os.environ.get(SPECIALISE_ENV))


def specialise_kernels(lengths: Iterable[int] | str) -> None:
    """Compile the DOP853 kernels of chains of these lengths for their length (``"all"``: every
    length; an empty list: none, the default unless ``GRANULAR_WSL_SPECIALISE_N`` says otherwise).

    A specialised kernel runs 2-3x faster than the generic one (``benchmarks/speed.py`` prints
    both) and gives the same numbers bit for bit (tested), but every new (length, lane count)
    costs a compilation of 30-40 s, once per machine (numba caches it on disk). The pipeline
    specialises the lengths of its config's chains (``workflow/rules/common.smk``); a study that
    runs many lengths once each is faster with the generic kernel."""
    global _specialised_lengths
    _specialised_lengths = "all" if lengths == "all" else _lengths_from(",".join(str(int(n)) for n in lengths))


def specialised_lengths() -> frozenset[int] | str:
    """The chain lengths :func:`kernel` specialises (``"all"``: every one)."""
    return _specialised_lengths


def kernel(n_particles: int, lanes: int) -> Callable:
    """The DOP853 kernel for one group of ``lanes`` chains of ``n_particles`` each: the kernel
    specialised for the length (:func:`_specialised_kernel`) if :func:`specialise_kernels` (or
    ``GRANULAR_WSL_SPECIALISE_N``) names it, else the generic one, which takes N as an argument
    (:func:`_group_kernel`: one compilation per L serves every length). Called with the kernel's
    arguments but N, which the returned wrapper supplies."""
    n, L = int(n_particles), int(lanes)
    specialised = _specialised_lengths == "all" or n in _specialised_lengths
    return _bound_kernel(n, L, specialised)


@cache
def _bound_kernel(n: int, L: int, specialised: bool) -> Callable:
    group = _specialised_kernel(n, L) if specialised else _group_kernel(L)

    def dop853_group(*args):
        return group(*args, n)

    return dop853_group


# ----------------------------------------------------------------------------------------------
# Python side
# ----------------------------------------------------------------------------------------------
_DEST1 = np.zeros(1, dtype=np.int64)  # one chain writes row 0
_WARM: set[Callable] = set()  # the kernels called once already (compiled or loaded)


def _chain_rows(chain: Chain, exc: Excitation, model: Model, solver: Solver) -> tuple[tuple[NDArray[np.float64], ...],
                                                                                   NDArray[np.float64], float]:
    """One chain's parameter rows R_ATOL .. R_LANE (for one lane), its excitation vector and its
    top linear eigenfrequency (rad/s), computed once per (chain, excitation, model, solver.atol)."""
    key = ("dop853 rows", chain_key(chain), exc, model, solver.atol)

    def compute():
        n = chain.n_particles
        inv_delta, klin, sc = chain_params(chain, model)
        delta = chain.delta
        scale = cached_velocity_scale(chain, exc)
        rows = (atol_vector(chain, exc, solver, scale), inv_delta, klin,
                np.full(n - 1, sc[P_F0M]), delta,
                chain.precompression_N * delta if model.contact == "hertz" else chain.k,
                np.full(n, sc[P_DAMP]), sc)
        for r in rows:
            r.flags.writeable = False
        return rows, excitation_params(exc), scale[1]
    return memo(key, compute)


def pack_parameters(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                    solver: Solver, lanes: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(par, ex, omega_max) of M = G * lanes chains: par (G, N_PAR, width) the rows R_ATOL ..
    R_LANE of each group's workspace (lane-major: index i*L + l), ex (G, L, N_EXC), and each
    chain's top linear eigenfrequency (rad/s, ``stiffness.cached_velocity_scale``)."""
    M = len(chains)
    L = lanes
    G = M // L
    n = chains[0].n_particles
    blocks = [_chain_rows(c, e, model, solver) for c, e in zip(chains, excitations)]
    par = np.zeros((G, N_PAR, row_width.py_func(n, L)))
    for r in range(N_PAR):
        a = np.array([b[0][r] for b in blocks])  # (M, k)
        k = a.shape[1]
        par[:, r, :k * L] = a.reshape(G, L, k).transpose(0, 2, 1).reshape(G, k * L) if L > 1 else a
    ex = np.array([b[1] for b in blocks]).reshape(G, L, N_EXC)
    return par, ex, np.array([b[2] for b in blocks])


class _OutputPool:
    """Output arrays of single-chain runs, reused across calls of the same shape: an array is
    handed out again only when nothing but the pool references it (``sys.getrefcount``), so a
    ``Simulation`` a caller still holds, or any view of its arrays, is never written again; the
    memory of one it dropped is reused without new page faults. Keeps at most ``max_bytes``
    (the least recently used shapes go first)."""

    def __init__(self, max_bytes: int = 64 * 2**20) -> None:
        self.max_bytes = max_bytes
        self._arrays: dict[tuple[int, ...], list[NDArray[np.float64]]] = {}
        self._lock = threading.Lock()

    def get(self, shape: tuple[int, ...]) -> NDArray[np.float64]:
        """A float64 array of ``shape`` that nothing else references (contents undefined)."""
        with self._lock:
            arrays = self._arrays.pop(shape, [])
            self._arrays[shape] = arrays  # now the most recently used
            for a in arrays:
                if sys.getrefcount(a) <= _FREE_REFS:
                    return a
            a = np.empty(shape)
            if a.nbytes <= self.max_bytes:
                arrays.append(a)
                self._evict()
            return a

    def _evict(self) -> None:
        total = sum(a.nbytes for arrays in self._arrays.values() for a in arrays)
        for shape in list(self._arrays):
            arrays = self._arrays[shape]
            while arrays and total > self.max_bytes:
                total -= arrays.pop(0).nbytes
            if not arrays:
                del self._arrays[shape]


#: references to a pooled array nobody else holds: the pool's list, the loop variable, getrefcount's argument
_FREE_REFS = 3
_POOL = _OutputPool()


def _check_out(a: NDArray[np.float64], shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64
            and a.flags.c_contiguous and a.flags.writeable):
        got = f"{type(a).__name__} {getattr(a, 'shape', '')} {getattr(a, 'dtype', '')}"
        raise ValueError(f"dop853-numba: out {name} must be a writeable C-contiguous float64 array of shape "
                         f"{shape} (samples, particles), got {got}. Fix: np.empty({shape})")
    return a


def _run_groups(n: int, L: int, par, ex, t_end: float, solver: Solver, n_t: int, every: int, max_steps: int,
                rec_u, rec_v, outs, dest, count_open: bool) -> tuple[NDArray[np.float64], float, float]:
    """The kernel on each group g (par[g], ex[g], dest[g]), in ``numba.get_num_threads()`` threads
    (the kernel releases the GIL). Returns each group's (status, n_steps, n_rejected, n_rhs,
    t_reached, n_open), the wall time and, on one thread, its CPU time (else NaN). The first call
    of a kernel in a process is preceded by a run to t = 0 with arguments of the same types:
    numba compiles or loads it then, so that the timed call is integration only."""
    k = kernel(n, L)
    args = (solver.dt_sample_s, n_t, every, solver.rtol, float(solver.max_step_s), int(max_steps), rec_u, rec_v,
            *outs)
    if k not in _WARM:
        k(par[0], ex[0], 0.0, *args, dest[0], count_open)
        _WARM.add(k)
    G = par.shape[0]
    stats = np.empty((G, 6))

    def one(g: int) -> None:
        stats[g] = k(par[g], ex[g], t_end, *args, dest[g], count_open)

    n_threads = min(int(nb.get_num_threads()), G)
    start = time.perf_counter()
    cpu = time.thread_time()
    if n_threads <= 1:
        for g in range(G):
            one(g)
        cpu = time.thread_time() - cpu
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            list(pool.map(one, range(G)))
        cpu = math.nan
    return stats, time.perf_counter() - start, cpu


def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
        max_steps: int = 20_000_000,
        out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
        save: Save | None = None) -> Simulation:
    """``dop853-numba``: compiled DOP853 solution of Eq. (4), (6a), (6b) from rest, sampled every
    ``dt_sample_s`` (called by ``integrate.simulate``, which checks the method and the stiffness).
    Raises SimulationError if the step size collapses, a state or a sample is non-finite or
    ``max_steps`` is exceeded (a stiff problem: ``radau-numba``, or ``auto`` to route by the
    stiffness test).

    ``save`` (``integrate.Save``): which particles, which of u and v, every k-th sample, and the
    energy of every particle (``Simulation.energy``), computed as the run goes; default u and v
    of every particle on every sample. ``out``: optional (u, v) arrays of the saved shape
    (samples, particles), float64, C-contiguous, that the kernel writes into and the result
    holds. Without it, the output memory of an earlier call of the same shape is reused once no
    result holds it any more (never while one does). With a Hertz contact law
    ``extra["contacts_open_fraction"]`` is the fraction of (sample, contact) pairs of the full
    grid with an open contact, x_j <= -1 (``physics.motion.contacts_open_fraction`` of u).
    """
    n = chain.n_particles
    save = Save() if save is None else save
    rec_u, rec_v = save.arrays(n)
    every = save.every
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    t_out = t_grid[::every]
    n_out = t_out.size
    par, ex, _ = pack_parameters([chain], [exc], model, solver, 1)
    if out is None:
        out_u = _POOL.get((n_out, rec_u.size))  # every row is written by the kernel when it returns OK
        out_v = _POOL.get((n_out, rec_v.size))
    else:
        out_u, out_v = (_check_out(a, (n_out, r.size), name) for a, r, name in zip(out, (rec_u, rec_v), ("u", "v")))
    out_w = _POOL.get((n_out,))  # u of the last particle: the wall force
    u0 = u0_compiled(t_out, ex[0, 0])
    out_e = np.empty((n_out, n if save.energy else 0))
    hertz = model.contact == "hertz"
    stats, wall, cpu = _run_groups(n, 1, par, ex, float(t_grid[-1]), solver, n_t, every, max_steps, rec_u, rec_v,
                              (out_u[None], out_v[None], out_w[None], out_e[None], u0[None]), _DEST1[None], hertz)
    status, n_steps, n_rej, n_rhs = (int(x) for x in stats[0, :4])
    t_reached, n_open = float(stats[0, 4]), int(stats[0, 5])
    if status != OK:
        raise SimulationError(f"{solver.method}: {STATUS_TEXT[status]} at t = {t_reached:.6g} s after {n_steps} "
                              f"steps (chain {chain.name!r}); for stiff cases use method 'radau-numba' or 'Radau' "
                              "(method 'auto' routes automatically)")
    extra: dict = {"n_rejected": int(n_rej), "kernel_cpu_s": cpu}
    if hertz:
        extra["contacts_open_fraction"] = n_open / (n_t * (n - 1))
    return Simulation(t=t_out, u=out_u, v=out_v, u0=u0, f_wall=wall_force(chain, out_w, model),
                      solver=solver.method, rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps),
                      n_rhs=int(n_rhs), wall_time_s=wall, extra=extra,
                      particles=None if save.particles is None else save.particle_indices(n),
                      energy=out_e if save.energy else None)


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


@dataclass
class SavedBatch(BatchResult):
    """A ``BatchResult`` with what ``Save`` asked for beyond the velocities: u[m, i, k] of particle
    ``record[k]`` (m; no columns unless "u" was asked for) and the energy of every particle
    energy[m, i, j] (J; None unless ``Save(energy=True)``). ``v`` has no columns unless "v" was
    asked for."""

    u: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0, 0)))
    energy: NDArray[np.float64] | None = None


def run_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
              solver: Solver, duration_s: float, record: Sequence[int] | None = None,
              max_steps: int = 20_000_000, lanes: int = 16,
              out: NDArray[np.float64] | None = None, *, save: Save | None = None) -> BatchResult:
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
    ``save`` (``integrate.Save``, instead of ``record``): the particles, which of u and v, every
    k-th sample, the energy of every particle; with u or the energy asked for the result is a
    :class:`SavedBatch`. Raises SimulationError naming the first chain (or group) that failed.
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
    if not (isinstance(lanes, int) and lanes >= 1):
        raise ValueError(f"simulate_batch: lanes must be a positive integer, got {lanes!r}")
    save = batch_save(save, record, n)
    rec_u, rec_v = save.arrays(n)
    rec = save.particle_indices(n)
    every = save.every
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    t_out = t_grid[::every]
    n_out = t_out.size
    L = lanes
    G = -(-M // L)
    # Lock-step groups take the smallest step of their chains, so group chains that need
    # similar steps: sorted by the drive's top frequency, then by the chain's top eigenfrequency
    # (10-30 % fewer steps than arbitrary groups in a frequency sweep; no effect when L = 1).
    omega_max = np.array([cached_velocity_scale(c, e)[1] for c, e in zip(chains, excitations)])
    order = np.lexsort((omega_max, [drive_max_frequency_hz(e) for e in excitations])) if L > 1 else np.arange(M)
    # pad the last group with copies of its last chain; a copy computes the same numbers bit
    # for bit in the same thread, so it may write the same output row
    slots = np.r_[order, np.full(G * L - M, order[-1])]
    dest = slots.reshape(G, L)
    par, ex, _ = pack_parameters([chains[m] for m in slots], [excitations[m] for m in slots], model, solver, L)
    shape = (M, n_out, rec_v.size)
    if out is None:
        out = np.empty(shape)
    elif not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
              and out.flags.c_contiguous and out.flags.writeable):
        raise ValueError(f"simulate_batch: out must be a writeable C-contiguous float64 array of shape {shape} "
                         f"(chains, grid points, recorded particles), got "
                         f"{getattr(out, 'shape', type(out))} {getattr(out, 'dtype', '')}")
    out_u = np.empty((M, n_out, rec_u.size))
    out_e = np.empty((M, n_out, n if save.energy else 0))
    u0 = np.array([u0_compiled(t_out, excitation_params(e)) for e in excitations]) if save.energy else np.empty((1, 0))
    gstats, wall, _ = _run_groups(n, L, par, ex, float(t_grid[-1]), solver, n_t, every, max_steps, rec_u, rec_v,
                               (out_u, out, np.empty((1, 0)), out_e, u0), dest, False)
    group_of = np.empty(M, dtype=np.int64)
    group_of[order] = np.arange(M) // L
    stats = gstats[group_of]  # a chain reports its group's steps (its own when L = 1)
    bad = np.flatnonzero(stats[:, 0] != OK)
    if bad.size:
        m = int(bad[0])
        raise SimulationError(f"batch chain {m} ({chains[m].name!r}): {STATUS_TEXT[int(stats[m, 0])]} at "
                              f"t = {stats[m, 4]:.6g} s")
    fields = dict(t=t_out, v=out, record=rec, n_steps=stats[:, 1].astype(np.int64),
                  n_rejected=stats[:, 2].astype(np.int64), n_rhs=stats[:, 3].astype(np.int64),
                  wall_time_s=wall, n_threads=int(nb.get_num_threads()))
    if rec_u.size or save.energy:
        return SavedBatch(**fields, u=out_u, energy=out_e if save.energy else None)
    return BatchResult(**fields)


def batch_save(save: Save | None, record: Sequence[int] | None, n_particles: int) -> Save:
    """The ``Save`` of a batch: ``save``, or the velocities of ``record`` (all particles if None);
    ValueError if both are given or ``record`` is not a list of particles."""
    if save is not None:
        if record is not None:
            raise ValueError("simulate_batch: give either record= or save=, not both (save=Save(particles=...) "
                             "names the particles)")
        save.particle_indices(n_particles)
        return save
    if record is None:
        return Save(variables=("v",))
    rec = np.asarray(record)
    if rec.ndim != 1 or rec.size == 0 or not np.issubdtype(rec.dtype, np.integer) or rec.min() < 0 \
            or rec.max() >= n_particles:
        raise ValueError(f"record must list particle indices in [0, {n_particles - 1}], got {record!r}")
    return Save(particles=tuple(int(i) for i in rec), variables=("v",))
