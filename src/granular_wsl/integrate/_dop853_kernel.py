"""The compiled DOP853 step loop (``dop853-numba``) and the choice of its compilation: per lane count
L, and per chain length N too for the lengths :func:`specialise_kernels` names.

The loop transcribes SciPy's ``DOP853`` (module docstring of ``integrate.dop853``) on the
workspace of ``_dop853_workspace``; the stage sums are the generated loops of ``_dop853_stages``.
"""
from __future__ import annotations

import math
import os
from functools import cache
from typing import Callable, Iterable

import numba as nb
import numpy as np

from ._dop853_stages import (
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
from ._dop853_workspace import (
    N_PAR,
    N_POINTS,
    R_ACC,
    R_ATOL,
    R_BUF,
    R_EXC,
    R_LANE,
    R_Q3,
    R_Q5,
    R_TS,
    W_ROWS,
    _drive,
    _energy,
    _first_of_range,
    _open_contacts,
    _rhs,
    interpolant,
)
from .compiled import BAD_EXCITATION, MAX_STEPS, NON_FINITE, OK, P_HERTZ, TOO_SMALL_STEP
from .drive import EX_V1, N_EXC, drive_kinds
from .tableau import N_STAGES, N_STAGES_EXTENDED


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _dop853(par, ex, t_end, dt_sample, n_t, every, rtol, max_step, max_steps, rec_u, rec_v,
            out_u, out_v, out_w, out_e, u0_out, dest, count_open, N, L):
    """Integrate L chains of N particles from y(0) at t = 0 (0 but particle 1's velocity,
    ex[l, EX_V1]) to t_end (packed parameters ``par``, excitation vectors ``ex`` (L, N_EXC));
    write the grid points 0, every, 2 every, ... < n_t of the output rows dest[l]: u of
    particles rec_u into out_u (rows, n_out, rec_u.size), v of rec_v into out_v, u of the last
    particle into out_w (rows, n_out) unless it has no columns,
    the energy of every particle into out_e (rows, n_out, N) unless it has none (with the drive
    u0_out (rows, n_out) on those points, ``drive.u0_compiled``).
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
    EXC = R_EXC * width
    TS = R_TS * width
    Q5 = R_Q5 * width
    Q3 = R_Q3 * width
    ACC = R_ACC * width
    BUF = R_BUF * width
    w = np.zeros(W_ROWS * width)
    K = np.zeros(N_STAGES_EXTENDED * width)
    K2 = K.reshape((N_STAGES_EXTENDED, width))  # the stages as rows: the right-hand side writes K2[s]
    for r in range(N_PAR):
        for q in range(width):
            w[ATOL + r * width + q] = par[r, q]
    kinds = drive_kinds(ex)  # a number, not a literal: the callees compile once per (N, L)
    if kinds < 0:
        return BAD_EXCITATION, 0, 0, 0, 0.0, 0
    moving = False  # some chain starts with a velocity (y(0) != 0)
    for l in range(L):
        for s in range(N_POINTS):
            for k in range(N_EXC):
                w[EXC + k * width + s * L + l] = ex[l, k]
        w[Y + NL + l] = ex[l, EX_V1]  # v_1(0); every other component of y(0) is 0
        moving |= ex[l, EX_V1] != 0.0
    hertz = w[(R_LANE * width) + P_HERTZ * L] != 0.0
    n_ru = rec_u.size
    n_rv = rec_v.size
    all_u = n_ru == N and _first_of_range(rec_u) == 0  # every particle recorded, in order
    all_v = n_rv == N and _first_of_range(rec_v) == 0
    wall = out_w.shape[1] > 0
    with_energy = out_e.shape[2] > 0
    count_open = count_open and hertz
    # the output needs the velocities; the displacements too for u, the wall, the energy, the gaps
    velocities_only = not (n_ru > 0 or wall or with_energy or count_open)
    for q in range(S):  # the grid point t = 0: y(0)
        w[BUF + q] = w[Y + q]
    for l in range(L):
        r0 = dest[l]
        for k in range(n_ru):  # the row copies are written out here (_dop853_workspace: reference counts)
            out_u[r0, 0, k] = w[BUF + l + rec_u[k] * L]
        for k in range(n_rv):
            out_v[r0, 0, k] = w[BUF + NL + l + rec_v[k] * L]
        if wall:
            out_w[r0, 0] = w[BUF + NC + l]
    # stage 0 as a number (non-literal, so that the callees compile once per (N, L))
    stage0 = np.int64(0)
    if with_energy:  # y(0) in row R_BUF; the actuator may already be displaced
        for l in range(L):
            _energy(w, l, hertz, u0_out[dest[l], 0], out_e, dest[l], stage0, N, L)
    n_open = 0
    t = 0.0
    for l in range(L):
        w[TS + l] = t
    _drive(w, kinds, N, L)
    if moving:
        for q in range(S):
            w[TMP + q] = w[Y + q]
    _rhs(K2, stage0, w, hertz, N, L, stage0)  # f(0, y(0)): row ROW_TMP is y(0)
    n_rhs = 1
    # Initial step: SciPy's select_initial_step (Hairer-Norsett-Wanner II.4, order 7), the scale
    # atol + |y(0)| rtol; the group takes its chains' smallest h0 and smallest h1. From y(0) = 0
    # (the actuator drives) d0 vanishes, so h0 = 1e-6 and the scale is atol.
    h0 = 1e-6
    if moving:
        h0 = math.inf
        for l in range(L):
            d0 = 0.0
            d1 = 0.0
            for i in range(2 * N):
                q = i * L + l
                sc_q = w[ATOL + q] + abs(w[Y + q]) * rtol
                d0 += (w[Y + q] / sc_q) ** 2
                d1 += (K[q] / sc_q) ** 2
            d0 = np.sqrt(d0 / (2 * N))
            d1 = np.sqrt(d1 / (2 * N))
            h0 = min(h0, 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1)
    h0 = min(h0, t_end)
    for q in range(S):
        w[TMP + q] = w[Y + q] + h0 * K[q] if moving else h0 * K[q]
    for l in range(L):
        w[TS + l] = t + h0
    _drive(w, kinds, N, L)
    stage1 = stage0 + 1  # K[1] as scratch (the first step writes it again)
    _rhs(K2, stage1, w, hertz, N, L, stage0)  # f(h0, y(0) + h0 f(0, y(0))): drive point 0, now at h0
    n_rhs += 1
    h_abs = min(100 * h0, t_end, max_step)
    for l in range(L):
        d1 = 0.0
        d2 = 0.0
        for i in range(2 * N):
            q = i * L + l
            sc_q = w[ATOL + q] + abs(w[Y + q]) * rtol if moving else w[ATOL + q]
            d1 += (K[q] / sc_q) ** 2
            d2 += ((K[width + q] - K[q]) / sc_q) ** 2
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
            _drive(w, kinds, N, L)
            # ---- one RK step (SciPy rk_step) ----
            for s in range(1, N_STAGES):
                stage_state(s, K, w, h, N, L)
                _rhs(K2, s, w, hertz, N, L, s)
            step_solution(K, w, h, N, L)
            _rhs(K2, stage0 + N_STAGES, w, hertz, N, L, stage0 + N_STAGES)  # c_12 = 1: at t + h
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
                _rhs(K2, s, w, hertz, N, L, s)
            n_rhs += N_STAGES_EXTENDED - N_STAGES - 1
            dense_coefficients(K, w, h, velocities_only, N, L)
            for jg in range(i_grid, j_end):
                keep = every == 1 or jg % every == 0
                x = (jg * dt_sample - t) / h
                x1 = 1.0 - x
                if keep:  # the state (or its velocities), checked finite, then the components asked for
                    n_bad = 0
                    for q in range(NL, S):  # loops from starts known at compile time vectorise (dense_coefficients)
                        b = interpolant(w, q, x, x1, F, Y, width)
                        w[BUF + q] = b
                        n_bad += not math.isfinite(b)
                    if not velocities_only:
                        for q in range(NL):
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
                    if all_u:  # every particle: indices LLVM can prove non-negative, so the copy vectorises
                        for k in range(N):
                            out_u[r0, j, k] = w[BUF + l + k * L]
                    else:
                        for k in range(n_ru):
                            out_u[r0, j, k] = w[BUF + l + rec_u[k] * L]
                    if all_v:
                        for k in range(N):
                            out_v[r0, j, k] = w[BUF + NL + l + k * L]
                    else:
                        for k in range(n_rv):
                            out_v[r0, j, k] = w[BUF + NL + l + rec_v[k] * L]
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
    :func:`_group_kernel`'s, the trailing N included (and ignored: it is the literal). Two closures,
    not one with a switch: a value chosen between the argument and the captured N would be typed
    as a plain integer, and the literal (the point of this kernel) would be lost."""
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

    dop853_group.compiled_name = f"dop853-N{n}-L{L}" if specialised else f"dop853-L{L}"  # one per compilation
    return dop853_group
