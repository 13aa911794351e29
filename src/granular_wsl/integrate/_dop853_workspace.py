"""The workspace of the compiled DOP853 (``dop853-numba``) and the pieces of its step that are not
the generated stage sums: the right-hand side of Eq. (4) with (6a)/(6b), the drive at the stage
times, the energy per particle, the count of open contacts and the dense-output interpolant.

Layout. One kernel (``_dop853_kernel``) integrates L chains at once on lane-major vectors
(index i*L + l: state component i of chain l); L = 1 is the single-chain path. Everything the
loops touch lives in the rows of one workspace matrix (the stages, the state, the parameters, the
drive values), so LLVM vectorises them without run-time alias checks or remainder loops where N
and L are compile-time constants. Rows 0 .. N_ROWS - 1 are those of the generated stage sums
(``_dop853_stages``); the rows below follow them.

Views and reference counts. A numba array view made inside the step loop (a slice, a row of a
matrix) takes and drops a reference on its array's memory: two atomic operations, called out of
line, and a compiled helper that receives arrays does the same for each argument unless numba's
reference-count pruning removes the pair, which it does not do reliably (it did not for a
helper with two loops, nor for a wrapper around a call). The loops run per right-hand side and
per grid point therefore index the workspace arrays directly, with the stages as a (16, width)
matrix made once per kernel call (``K[s, q]``: an index LLVM can prove non-negative for the
vectoriser, which ``s * width + q`` is not); the row copies of a grid point are written out in
the kernel.
"""
from __future__ import annotations

import numba as nb

from ._dop853_stages import LANE_WIDTH_MIN, N_ROWS, ROW_TMP, row_width
from .compiled import (
    N_SCALARS,
    P_EA,
    P_EE,
    P_F0M,
    P_INVDA,
    P_INVDE,
    P_KAM,
    P_KEM,
    P_MASS,
    X_SERIES,
    g_exact,
    g_series,
    hertz_potential,
    spring_potential,
)
from .drive import N_EXC, drive_points
from .tableau import N_STAGES_EXTENDED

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
def _rhs(K, s, w, hertz, N, L, p):
    """K[s] = F(t, row ROW_TMP) for L chains of N particles (Eq. 4 with 6a/6b) with the drive of
    drive point p (stage p's time); K is the stages as a (16, width) matrix. The arithmetic of
    ``compiled.rhs`` component by component, in its order (the end-spring forces rounded before
    they enter the velocity equations, as there; the series / exact switch of the Hertz force is
    taken per group of lanes; tested bit for bit)."""
    width = row_width(N, L)
    NL = N * L
    NC = (N - 1) * L
    y = ROW_TMP * width
    INVD = R_INVD * width
    KLIN = R_KLIN * width
    F0C = R_F0C * width
    DAMP = R_DAMP * width
    LANE = R_LANE * width
    FORCE = R_FORCE * width
    U0 = R_ACC * width + 3 * L
    FA = U0 + L  # the end-spring forces of each lane
    FE = U0 + 2 * L
    for l in range(L):  # u0 = amplitude times sine, rounded on its own as ``drive.drive_u0`` gives it to
        #                 ``compiled.rhs`` (the + 0.0 keeps the product out of the FMA with - u_1)
        w[U0 + l] = w[R_AMP * width + p * L + l] * w[R_SIN * width + p * L + l] + 0.0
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
        K[s, q] = w[y + NL + q]
    for l in range(L):
        K[s, NL + l] = w[FA + l] - w[FORCE + l] - w[DAMP + l] * w[y + NL + l]
    for q in range(L, NC):
        K[s, NL + q] = w[FORCE + q - L] - w[FORCE + q] - w[DAMP + q] * w[y + NL + q]
    for l in range(L):
        q = NC + l
        K[s, NL + q] = w[FORCE + q - L] - w[FE + l] - w[DAMP + q] * w[y + NL + q]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _drive(w, kinds, N, L):
    """The drive of every lane at all N_POINTS drive points (times in row R_TS): amplitudes into
    row R_AMP, sines of the phase into row R_SIN (``kinds``: the group's, ``drive.drive_kinds``).
    All points every time, so that every offset is known at compile time: the step needs points
    1..15, the start point 0 (whose time then stays), and a point's value depends on its time only."""
    width = row_width(N, L)
    drive_points(w, R_TS * width, R_AMP * width, R_SIN * width, R_EXC * width, R_SCR * width, width,
                 N_POINTS * L, kinds)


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
