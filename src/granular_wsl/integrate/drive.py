"""The compiled drives: every excitation kind of ``physics.excitation.EXCITATIONS`` as the numba
kernels see it, coded as a parameter vector (:func:`excitation_params`: the kind's code of
:data:`KIND_CODES`, its ``compiled_params``, the initial velocity of particle 1), with the same
formulas as ``physics.excitation`` (the tests check them against
``physics.excitation.actuator_displacement``), the sine by a branch-free polynomial so that the
lanes' sines vectorise (:func:`sin_reduced`). A vector whose kind code is not in
:data:`KIND_CODES` is refused by every kernel before it starts (``kind_known``, ``drive_kinds``:
status BAD_EXCITATION). Compiled with ``fastmath={"contract"}`` only, as ``integrate.compiled``.
"""
from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.excitation import EXCITATIONS, Excitation

# Layout of the excitation vector: kind code (KIND_CODES), A, then per kind (its compiled_params)
#   chirp: f_start, f_end, T, taper      gmsp: f_c, fwhm, t0, (unused)      impact: A = 0, (unused)
# and last (EX_V1) the velocity of particle 1 at t = 0 (every kind; 0 for the actuator drives).
N_EXC = 7
EX_V1 = 6
KIND_CHIRP, KIND_GMSP, KIND_IMPACT = 0.0, 1.0, 2.0
#: the compiled code of every excitation kind the kernels know, by ``Excitation.kind``
KIND_CODES = {"chirp": KIND_CHIRP, "gmsp": KIND_GMSP, "impact": KIND_IMPACT}
# bits of :func:`drive_kinds`: which kinds a group of excitation vectors holds
HAS_CHIRP, HAS_GMSP, HAS_STILL = 1, 2, 4


#: Taylor coefficients (-1)^k / (2k+1)! of sin x / x in x^2, k = 1..10 (remainder on
#: |x| <= pi/2 below (pi/2)^22 / 23! = 1.2e-18)
SIN_TAYLOR = tuple((-1.0) ** k / math.factorial(2 * k + 1) for k in range(1, 11))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def sin_reduced(x: float) -> float:
    """sin(x) for |x| <= pi, branch-free so that loops over chains vectorise (libm's sine does
    not): folded to |x| <= pi/2 by sin(pi - x) = sin(x), then the Taylor polynomial to x^21.
    Within 2e-16 of libm's sine (the fold's rounding of pi; tested)."""
    if x > 0.5 * np.pi:
        x = np.pi - x
    elif x < -0.5 * np.pi:
        x = -np.pi - x
    x2 = x * x
    p = SIN_TAYLOR[9]
    p = SIN_TAYLOR[8] + x2 * p
    p = SIN_TAYLOR[7] + x2 * p
    p = SIN_TAYLOR[6] + x2 * p
    p = SIN_TAYLOR[5] + x2 * p
    p = SIN_TAYLOR[4] + x2 * p
    p = SIN_TAYLOR[3] + x2 * p
    p = SIN_TAYLOR[2] + x2 * p
    p = SIN_TAYLOR[1] + x2 * p
    p = SIN_TAYLOR[0] + x2 * p
    return x + x * (x2 * p)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def chirp_phase(t: float, f1: float, f2: float, T: float) -> float:
    """Phase of the chirp at t with whole cycles removed, in [-pi, pi]."""
    cycles = f1 * t + (f2 - f1) * t**2 / (2 * T)
    return 2 * np.pi * (cycles - np.floor(cycles + 0.5))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def chirp_window(t: float, T: float, r: float) -> float:
    """Cosine-squared taper over the chirp's first and last r seconds (1 in between)."""
    w = 1.0
    if r > 0.0:
        if t < r:
            w = np.sin(np.pi * t / (2 * r)) ** 2
        if t > T - r:
            w = np.sin(np.pi * (T - t) / (2 * r)) ** 2
    return w


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def gmsp_exponent(s: float, fwhm: float) -> float:
    """Exponent of the pulse's Gaussian envelope at s = t - t0."""
    return -4 * math.log(2.0) * s**2 / fwhm**2


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def gmsp_phase(s: float, fc: float) -> float:
    """Phase of the pulse's carrier at s = t - t0 with whole cycles removed, in [-pi, pi]."""
    cycles = fc * s
    return 2 * np.pi * (cycles - np.floor(cycles + 0.5))


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # not inlined: inlining its branches slows rhs 2x
def drive_parts(t: float, ex: NDArray[np.float64]) -> tuple[float, float]:
    """(amplitude, phase) with u0(t) = amplitude * sin(phase), phase in [-pi, pi].

    Same formulas as ``excitation.actuator_displacement``, except that whole cycles are removed
    from the phase before the sine; u0 then differs from NumPy's by the rounding of the phase
    itself, a few ulp of 2 pi f t (tested). An unknown kind code gives a NaN amplitude; the
    kernels refuse such a vector before they start (status BAD_EXCITATION).
    """
    A = ex[1]
    if ex[0] == KIND_CHIRP:
        T = ex[4]
        if t < 0.0 or t > T:
            return 0.0, 0.0
        return A * chirp_window(t, T, ex[5]), chirp_phase(t, ex[2], ex[3], T)
    if ex[0] == KIND_GMSP:
        s = t - ex[4]
        return A * np.exp(gmsp_exponent(s, ex[3])), gmsp_phase(s, ex[2])
    if ex[0] == KIND_IMPACT:  # the actuator stays at rest
        return 0.0, 0.0
    return math.nan, 0.0


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def drive_u0(t: float, ex: NDArray[np.float64]) -> float:
    """Actuator displacement u0(t) (Eqs. of ``excitation``; see ``drive_parts``)."""
    amp, phase = drive_parts(t, ex)
    return amp * sin_reduced(phase)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def kind_known(code: float) -> bool:
    """Whether the compiled drives know the kind code (a value of :data:`KIND_CODES`)."""
    return code == KIND_CHIRP or code == KIND_GMSP or code == KIND_IMPACT


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def drive_kinds(ex: NDArray[np.float64]) -> int:
    """The kinds of the rows of ``ex`` (L, N_EXC) as bits (HAS_CHIRP, ...) for
    :func:`drive_points`, or -1 if a row carries a kind code the compiled drives do not know."""
    kinds = 0
    for l in range(ex.shape[0]):
        code = ex[l, 0]
        if not kind_known(code):
            return -1
        if code == KIND_CHIRP:
            kinds |= HAS_CHIRP
        if code == KIND_GMSP:
            kinds |= HAS_GMSP
        if code == KIND_IMPACT:
            kinds |= HAS_STILL
    return kinds


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def excitation_kinds_known(ex: NDArray[np.float64]) -> bool:
    """Whether every row of ``ex`` (L, N_EXC) carries a kind code the compiled drives know."""
    return drive_kinds(ex) >= 0


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def drive_points(w, TS, AMP, SIN, EXC, SCR, width, m, kinds):
    """The drive at m points held in rows of one array w (row r at w[r * width:]; point p at index
    p of each): times w[TS + p], entry k of its excitation vector (kind, A, p2 .. p5:
    ``excitation_params``) at w[EXC + k * width + p]; u0 = amp * sine with the amplitude into
    w[AMP + p] and the sine of the phase into w[SIN + p], ``drive_parts``' amplitude and the sine of
    its phase bit for bit, in loops that vectorise (a kernel multiplies the two where it uses u0, as
    ``drive_u0`` does). Chirps: every point's phase and sine at once, then the points inside a
    taper again with their window (libm's sine, as ``drive_parts``). Pulses: the exponents and
    phases at once, libm's exp point by point, then the sines at once. ``kinds``: the kinds some
    point has (bits of :func:`drive_kinds`); 2 m values of scratch from w[SCR]. Offsets, not
    views: a view made per step costs two atomic reference counts (``integrate._dop853_workspace``)."""
    KIND = EXC
    A = EXC + width
    P2 = EXC + 2 * width
    P3 = EXC + 3 * width
    P4 = EXC + 4 * width
    P5 = EXC + 5 * width
    if kinds & HAS_CHIRP:
        taper = False
        for p in range(m):
            t = w[TS + p]
            inside = (t >= 0.0) & (t <= w[P4 + p])
            s = sin_reduced(chirp_phase(t, w[P2 + p], w[P3 + p], w[P4 + p]))
            w[AMP + p] = w[A + p] if inside else 0.0
            w[SIN + p] = s if inside else 0.0
            taper |= inside & ((t < w[P5 + p]) | (t > w[P4 + p] - w[P5 + p]))
        if taper:
            for p in range(m):
                t = w[TS + p]
                T = w[P4 + p]
                r = w[P5 + p]
                if w[KIND + p] == KIND_CHIRP and r > 0.0 and t >= 0.0 and t <= T and (t < r or t > T - r):
                    w[AMP + p] = w[A + p] * chirp_window(t, T, r)
    if kinds & HAS_GMSP:
        for p in range(m):
            s = w[TS + p] - w[P4 + p]
            w[SCR + p] = gmsp_exponent(s, w[P3 + p])
            w[SCR + m + p] = gmsp_phase(s, w[P2 + p])
        for p in range(m):
            w[SCR + p] = np.exp(w[SCR + p])
        for p in range(m):
            gmsp = w[KIND + p] == KIND_GMSP
            a = w[A + p] * w[SCR + p]
            s = sin_reduced(w[SCR + m + p])
            w[AMP + p] = a if gmsp else w[AMP + p]
            w[SIN + p] = s if gmsp else w[SIN + p]
    if kinds & HAS_STILL:  # kinds whose actuator stays at rest: u0 = 0 (after the loops above wrote every point)
        for p in range(m):
            still = w[KIND + p] == KIND_IMPACT
            w[AMP + p] = 0.0 if still else w[AMP + p]
            w[SIN + p] = 0.0 if still else w[SIN + p]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def _u0_points(t: NDArray[np.float64], ex: NDArray[np.float64]) -> NDArray[np.float64]:
    """u0 of one excitation on the times t: ``drive_points``' loops with the vector's entries as
    scalars (the same operations, so the same values bit for bit)."""
    n = t.size
    out = np.empty(n)
    A = ex[1]
    if ex[0] == KIND_CHIRP:
        f1, f2, T, r = ex[2], ex[3], ex[4], ex[5]
        taper = False
        for p in range(n):
            inside = (t[p] >= 0.0) & (t[p] <= T)
            s = sin_reduced(chirp_phase(t[p], f1, f2, T))
            out[p] = A * s if inside else 0.0 * 0.0
            taper |= inside & ((t[p] < r) | (t[p] > T - r))
        if taper:
            for p in range(n):
                if r > 0.0 and t[p] >= 0.0 and t[p] <= T and (t[p] < r or t[p] > T - r):
                    out[p] = (A * chirp_window(t[p], T, r)) * sin_reduced(chirp_phase(t[p], f1, f2, T))
    elif ex[0] == KIND_GMSP:
        fc, fwhm, t0 = ex[2], ex[3], ex[4]
        phase = np.empty(n)
        for p in range(n):
            out[p] = gmsp_exponent(t[p] - t0, fwhm)
            phase[p] = gmsp_phase(t[p] - t0, fc)
        for p in range(n):
            out[p] = np.exp(out[p])
        for p in range(n):
            out[p] = (A * out[p]) * sin_reduced(phase[p])
    else:  # KIND_IMPACT: the actuator stays at rest
        for p in range(n):
            out[p] = 0.0
    return out


def u0_compiled(t: NDArray[np.float64], ex: NDArray[np.float64]) -> NDArray[np.float64]:
    """Compiled u0(t) on an array of times: the drive as the kernels see it (``Simulation.u0`` of
    the compiled path; tested against ``excitation.actuator_displacement``). ValueError for a
    vector whose kind code the compiled drives do not know."""
    ex = np.ascontiguousarray(ex, dtype=np.float64)
    if ex.shape != (N_EXC,) or ex[0] not in KIND_CODES.values():
        raise ValueError(f"u0_compiled: {ex!r} is not an excitation vector of a known kind (codes {KIND_CODES}); "
                         "build it with drive.excitation_params from an excitation of physics.excitation")
    return _u0_points(np.ascontiguousarray(t, dtype=np.float64), ex)


def excitation_params(exc: Excitation) -> NDArray[np.float64]:
    """The compiled code's parameter vector of an excitation (layout in the module source): its
    kind's code, ``exc.compiled_params()`` and ``exc.initial_velocity_m_per_s``."""
    code = KIND_CODES.get(getattr(exc, "kind", None)) if isinstance(exc, Excitation) else None
    if code is None:
        raise TypeError(f"compiled drive: unknown excitation {exc!r}; the compiled kernels know the kinds "
                        f"{sorted(KIND_CODES)} of physics.excitation.EXCITATIONS ({sorted(EXCITATIONS)})")
    return np.array([code, *exc.compiled_params(), exc.initial_velocity_m_per_s])
