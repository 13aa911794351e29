"""Compiled pieces shared by the compiled integrators (``dop853``, ``radau``, ``symplectic``):
the right-hand side of Eq. (4) with (6a)/(6b) for one chain and for L chains in lock step, the
drives, the packing of a chain and an excitation into parameter vectors, the status codes and
the conversion of a kernel's output into a ``Simulation``.

Right-hand side. As in ``physics.motion.make_rhs`` the forces are written relative to the
static state, f_j = F_j - F0 = F0 g(x_j), x_j = (u_j - u_{j+1})/delta_j, so nothing of size F0
cancels. ``physics.motion.hertz_dynamic_force`` evaluates g(x) = (1+x)_+^{3/2} - 1 as
expm1(1.5 log1p(max(x, -1))); here we use the algebraically identical, cancellation-free

    s = sqrt(1 + x_c),  g = x_c (2 + x_c + s) / (1 + s),     x_c = max(x, -1)

(from s^3 - 1 = (s - 1)(s^2 + s + 1) and s - 1 = x_c/(1 + s)), one square root and one division
instead of a log and an exp, which LLVM vectorises; and when every contact of the chain is within
|x| < 0.05 of the static state (the paper's drives: |x| <= 0.012), the binomial series of g to 11
terms (Horner, no sqrt or division; truncation < 3.3e-18 relative). All three forms agree to
3 ulp (tested). The clamp is exact: x <= -1 gives s = 0 and g = -1 (the contact carries no
force, F_j = 0). The clamp is written ``if x < -1: x = -1``, which leaves NaN untouched, so a
NaN overlap is never read as an open contact; any non-finite state stops the run with
``SimulationError``.

Excitations. The kinds of ``physics.excitation.EXCITATIONS`` are re-implemented inside numba
with the same formulas, coded as a parameter vector (:func:`excitation_params`: the kind's code
of :data:`KIND_CODES`, its ``compiled_params``, the initial velocity of particle 1), the sine
by a branch-free polynomial so that the lanes' sines vectorise (:func:`sin_reduced`); the tests
check them against ``physics.excitation.actuator_displacement``. A vector whose kind code is not
in :data:`KIND_CODES` is refused by every kernel before it starts (status BAD_EXCITATION).

Floating point. Every kernel is compiled with ``fastmath={"contract"}`` only: LLVM may fuse a
multiply and an add into one FMA (one rounding instead of two), nothing else (no reassociation,
no assumption that values are finite, so NaN checks keep working).

Compile cost and the cache. Everything is ``cache=True``: the first call in a fresh environment
compiles (cold), later processes load the cache from ``integrate/__pycache__`` (warm). numba
checks a cached function against its own file only, yet the kernels inline this module's
functions; so importing this module drops the cache of ``integrate/`` whenever any of its files
changed (:func:`drop_stale_cache`).
"""
from __future__ import annotations

import hashlib
import math
import os
from pathlib import Path

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import EXCITATIONS, Excitation
from ..physics.motion import Model, wall_force
from .base import Simulation, SimulationError, Solver

# Layout of the scalar parameter vector of one chain. P_MASS, P_EA, P_EE serve the energy per
# particle of ``dop853``'s on-the-fly reduction: m, and F0 delta_a, F0 delta_e (k_a, k_e if linear).
P_F0M, P_INVDA, P_INVDE, P_KAM, P_KEM, P_DAMP, P_HERTZ, P_MASS, P_EA, P_EE = range(10)
N_SCALARS = 10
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

# Status codes of the compiled integrators.
OK, TOO_SMALL_STEP, NON_FINITE, MAX_STEPS, BAD_EXCITATION = 0, 1, 2, 3, 4
STATUS_TEXT = {TOO_SMALL_STEP: "step size fell below 10 ulp of t (stiff or singular problem)",
               NON_FINITE: "non-finite state (NaN/inf): check the chain's stiffnesses and the drive",
               MAX_STEPS: "exceeded max_steps",
               BAD_EXCITATION: f"unknown excitation kind code (known: {KIND_CODES}; build the vector "
                               "with compiled.excitation_params)"}


def kernel_fingerprint(folder: Path | None = None) -> str:
    """sha256 (16 hex digits) of the compiled integrators' sources (every ``*.py`` of ``integrate/``)."""
    folder = Path(__file__).resolve().parent if folder is None else Path(folder)
    h = hashlib.sha256()
    for f in sorted(folder.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def drop_stale_cache(cache: Path | None = None, current: str | None = None) -> bool:
    """Delete numba's cache files (``*.nbi``, ``*.nbc``) of ``integrate/`` unless they were made
    from the current sources (their fingerprint is kept in ``numba-code-fingerprint`` beside
    them). Returns whether anything was dropped. A read-only install is left alone."""
    cache = Path(__file__).resolve().parent / "__pycache__" if cache is None else Path(cache)
    stamp = cache / "numba-code-fingerprint"
    current = kernel_fingerprint() if current is None else current
    try:
        if stamp.is_file() and stamp.read_text().strip() == current:
            return False
        for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(current + "\n")
        os.replace(tmp, stamp)
    except OSError:  # read-only installation: nothing of ours can be stale there
        return False
    return True


drop_stale_cache()  # before any kernel of integrate/ loads its cache (kernels compile on first call)


# ----------------------------------------------------------------------------------------------
# Excitation and right-hand side (compiled)
# ----------------------------------------------------------------------------------------------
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
def drive_points(ts, amp, sine, kind, A, p2, p3, p4, p5, kinds, scratch):
    """The drive at the points ts (one excitation vector per point, its entries in kind, A,
    p2 .. p5: ``excitation_params``): u0(ts[p]) = amp[p] * sine[p], ``drive_parts``' amplitude
    and the sine of its phase bit for bit, in loops that vectorise (a kernel multiplies the two
    where it uses u0, as ``drive_u0`` does). Chirps: every point's phase and sine at once, then
    the points inside a taper again with their window (libm's sine, as ``drive_parts``). Pulses:
    the exponents and phases at once, libm's exp point by point, then the sines at once.
    ``kinds``: the kinds some point has (bits of :func:`drive_kinds`); ``scratch`` holds 2 ts.size
    values."""
    m = ts.size
    if kinds & HAS_CHIRP:
        taper = False
        for p in range(m):
            t = ts[p]
            inside = (t >= 0.0) & (t <= p4[p])
            s = sin_reduced(chirp_phase(t, p2[p], p3[p], p4[p]))
            amp[p] = A[p] if inside else 0.0
            sine[p] = s if inside else 0.0
            taper |= inside & ((t < p5[p]) | (t > p4[p] - p5[p]))
        if taper:
            for p in range(m):
                t = ts[p]
                T = p4[p]
                r = p5[p]
                if kind[p] == KIND_CHIRP and r > 0.0 and t >= 0.0 and t <= T and (t < r or t > T - r):
                    amp[p] = A[p] * chirp_window(t, T, r)
    if kinds & HAS_GMSP:
        for p in range(m):
            s = ts[p] - p4[p]
            scratch[p] = gmsp_exponent(s, p3[p])
            scratch[m + p] = gmsp_phase(s, p2[p])
        for p in range(m):
            scratch[p] = np.exp(scratch[p])
        for p in range(m):
            gmsp = kind[p] == KIND_GMSP
            a = A[p] * scratch[p]
            s = sin_reduced(scratch[m + p])
            amp[p] = a if gmsp else amp[p]
            sine[p] = s if gmsp else sine[p]
    if kinds & HAS_STILL:  # kinds whose actuator stays at rest: u0 = 0 (after the loops above wrote every point)
        for p in range(m):
            still = kind[p] == KIND_IMPACT
            amp[p] = 0.0 if still else amp[p]
            sine[p] = 0.0 if still else sine[p]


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
                         "build it with compiled.excitation_params from an excitation of physics.excitation")
    return _u0_points(np.ascontiguousarray(t, dtype=np.float64), ex)


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def g_exact(x: float) -> float:
    """(1 + x)_+^{3/2} - 1, cancellation-free; NaN stays NaN (a NaN is never an open contact)."""
    if x < -1.0:
        x = -1.0
    s = np.sqrt(1.0 + x)
    return x * (2.0 + x + s) / (1.0 + s)


#: below this |x| the binomial series of g is used (remainder < 3.3e-18 relative, see g_series)
X_SERIES = 0.05


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def g_series(x: float) -> float:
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


#: Taylor coefficients C(3/2, k) / (k + 1), k = 1..11, of the contact potential
#: G(x) = int_0^x g = sum_k C(3/2, k) x^(k+1) / (k+1): ``g_series`` integrated term by term (its
#: remainder bound holds a fortiori)
G_SERIES = tuple(math.prod(1.5 - i for i in range(k)) / math.factorial(k) / (k + 1) for k in range(1, 12))


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def hertz_potential(x: float) -> float:
    """G(x) = 2/5 ((1 + x)_+^{5/2} - 1) - x of ``physics.energy`` (dimensionless): its series for
    |x| < X_SERIES, else expm1/log1p as there (beyond the gap g = -1 and G grows like -x)."""
    if abs(x) < X_SERIES:
        p = G_SERIES[10]
        for k in range(9, -1, -1):
            p = G_SERIES[k] + x * p
        return x * x * p
    xc = max(x, -1.0)
    G = 0.4 * math.expm1(2.5 * math.log1p(xc)) - xc
    return G - (x - xc) if x < -1.0 else G


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def spring_potential(x: float) -> float:
    """int_0^x max(s, -1) ds of the one-sided end springs (dimensionless), as ``physics.energy``."""
    return 0.5 * x * x if x >= -1.0 else -0.5 - x


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def hertz_g_series_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled series form of g (tests; valid for |x| < X_SERIES)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = g_series(x[i])
    return out


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def hertz_g_compiled(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Vectorised compiled g(x) (for tests against ``dynamics.hertz_dynamic_force``)."""
    out = np.empty(x.size)
    for i in range(x.size):
        out[i] = g_exact(x[i])
    return out


@nb.njit(cache=True, inline="always", error_model="numpy", fastmath={"contract"})
def rhs(t: float, y: NDArray[np.float64], dy: NDArray[np.float64], f: NDArray[np.float64],
         inv_delta: NDArray[np.float64], klin_m: NDArray[np.float64], sc: NDArray[np.float64],
         ex: NDArray[np.float64]) -> None:
    """dy = F(t, y) for y = [u_1..u_N, v_1..v_N]; ``f`` is scratch of length N-1 (dynamic forces / m)."""
    n = y.size // 2
    nc = n - 1
    F0m = sc[P_F0M]
    damp = sc[P_DAMP]
    u0 = drive_u0(t, ex)
    if sc[P_HERTZ] != 0.0:
        # series form unless some contact is far from the static state (see _dop853_workspace._rhs)
        n_far = 0
        for j in range(nc):
            x = (y[j] - y[j + 1]) * inv_delta[j]
            n_far += abs(x) >= X_SERIES
            f[j] = F0m * g_series(x)
        if n_far > 0:
            for j in range(nc):
                f[j] = F0m * g_exact((y[j] - y[j + 1]) * inv_delta[j])
        xa = (u0 - y[0]) * sc[P_INVDA]
        if xa < -1.0:
            xa = -1.0
        xe = y[nc] * sc[P_INVDE]
        if xe < -1.0:
            xe = -1.0
        fa = F0m * xa
        fe = F0m * xe
    else:
        for j in range(nc):
            f[j] = klin_m[j] * (y[j] - y[j + 1])
        fa = sc[P_KAM] * (u0 - y[0])
        fe = sc[P_KEM] * y[nc]
    for i in range(n):
        dy[i] = y[n + i]
    dy[n] = fa - f[0] - damp * y[n]
    for i in range(1, nc):
        dy[n + i] = f[i - 1] - f[i] - damp * y[n + i]
    dy[n + nc] = f[nc - 1] - fe - damp * y[n + nc]



# ----------------------------------------------------------------------------------------------
# Python side: packing parameters, kernel output -> Simulation
# ----------------------------------------------------------------------------------------------
def excitation_params(exc: Excitation) -> NDArray[np.float64]:
    """The compiled code's parameter vector of an excitation (layout in the module source): its
    kind's code, ``exc.compiled_params()`` and ``exc.initial_velocity_m_per_s``."""
    code = KIND_CODES.get(getattr(exc, "kind", None)) if isinstance(exc, Excitation) else None
    if code is None:
        raise TypeError(f"compiled drive: unknown excitation {exc!r}; the compiled kernels know the kinds "
                        f"{sorted(KIND_CODES)} of physics.excitation.EXCITATIONS ({sorted(EXCITATIONS)})")
    return np.array([code, *exc.compiled_params(), exc.initial_velocity_m_per_s])


def chain_params(chain: Chain, model: Model) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(inv_delta, k_lin/m, scalars) of one chain for the compiled right-hand side.

    ``Chain`` refuses non-finite or non-positive beta, mass, F0 and springs at construction, so
    a NaN stiffness never reaches the kernel (where it could be mistaken for an open contact)."""
    m = chain.mass
    sc = np.zeros(N_SCALARS)
    sc[P_F0M] = chain.precompression_N / m
    sc[P_INVDA] = 1.0 / chain.delta_actuator
    sc[P_INVDE] = 1.0 / chain.delta_wall
    sc[P_KAM] = chain.k_actuator / m
    sc[P_KEM] = chain.k_wall / m
    sc[P_DAMP] = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    hertz = model.contact == "hertz"
    sc[P_HERTZ] = 1.0 if hertz else 0.0
    sc[P_MASS] = m
    sc[P_EA] = chain.precompression_N * chain.delta_actuator if hertz else chain.k_actuator
    sc[P_EE] = chain.precompression_N * chain.delta_wall if hertz else chain.k_wall
    return 1.0 / chain.delta, chain.k / m, sc


def finish_run(chain: Chain, model: Model, solver: Solver, t_grid: NDArray[np.float64], ex: NDArray[np.float64],
               out_u: NDArray[np.float64], out_v: NDArray[np.float64], status: int, n_steps: int, n_rhs: int,
               t_reached: float, wall: float, extra: dict, hint: str = "") -> Simulation:
    """A compiled kernel's outputs as a ``Simulation``: SimulationError for a failed status or a
    non-finite sample (nothing is returned then), else the drive record the kernel saw and the
    wall force. Shared by ``dop853-numba`` and ``radau-numba``."""
    if status != OK:
        raise SimulationError(f"{solver.method}: {STATUS_TEXT[status]} at t = {t_reached:.6g} s "
                              f"after {n_steps} steps (chain {chain.name!r}){hint}")
    if not (np.all(np.isfinite(out_u)) and np.all(np.isfinite(out_v))):
        raise SimulationError(f"{solver.method}: non-finite sampled values (chain {chain.name!r})")
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=u0_compiled(t_grid, ex),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=solver.method,
                      rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps), n_rhs=int(n_rhs),
                      wall_time_s=wall, extra=extra)


def rhs_compiled(chain: Chain, exc: Excitation, model: Model, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
    """One evaluation of the compiled right-hand side (for tests against ``dynamics.make_rhs``)."""
    inv_delta, klin_m, sc = chain_params(chain, model)
    dy = np.empty_like(y, dtype=float)
    rhs(float(t), np.asarray(y, float), dy, np.empty(chain.n_particles - 1), inv_delta, klin_m, sc,
         excitation_params(exc))
    return dy

