"""Compiled pieces shared by the compiled integrators (``dop853``, ``radau``, ``symplectic``):
the right-hand side of Eq. (4) with (6a)/(6b) for one chain and for L chains in lock step, the
packing of a chain into its parameter vectors and the status codes.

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

Excitations. The compiled drives live in ``integrate.drive`` (re-exported here for the kernels).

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

import contextlib
import hashlib
import math
import os
from collections.abc import Iterator
from pathlib import Path

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation
from ..physics.motion import Model
from .drive import KIND_CODES, drive_u0, excitation_params

# Layout of the scalar parameter vector of one chain. P_MASS, P_EA, P_EE serve the energy per
# particle of ``dop853``'s on-the-fly reduction: m, and F0 delta_a, F0 delta_e (k_a, k_e if linear).
P_F0M, P_INVDA, P_INVDE, P_KAM, P_KEM, P_DAMP, P_HERTZ, P_MASS, P_EA, P_EE = range(10)
N_SCALARS = 10

# Status codes of the compiled integrators.
OK, TOO_SMALL_STEP, NON_FINITE, MAX_STEPS, BAD_EXCITATION = 0, 1, 2, 3, 4
STATUS_TEXT = {TOO_SMALL_STEP: "step size fell below 10 ulp of t (stiff or singular problem)",
               NON_FINITE: "non-finite state (NaN/inf): check the chain's stiffnesses and the drive",
               MAX_STEPS: "exceeded max_steps",
               BAD_EXCITATION: f"unknown excitation kind code (known: {KIND_CODES}; build the vector "
                               "with drive.excitation_params)"}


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


@contextlib.contextmanager
def compile_lock(name: str) -> Iterator[None]:
    """Hold an exclusive file lock named ``name`` beside numba's cache of ``integrate/`` around a
    kernel's first call in a process: of processes making the same first call side by side (jobs
    started together on a chain length no warm-up compiled), one compiles and writes the cache,
    the others wait and then load it, instead of each compiling the same kernel. Without
    ``fcntl`` (Windows) or a writable cache folder (a read-only install) it holds nothing."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover (not on POSIX)
        yield
        return
    path = Path(__file__).resolve().parent / "__pycache__" / f".compile-{name}.lock"
    try:
        path.parent.mkdir(exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError:
        yield
        return
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


@nb.njit(cache=True, error_model="numpy")
def open_contacts_count(u: NDArray[np.float64], u0: NDArray[np.float64], delta: NDArray[np.float64],
                        delta_actuator: float, delta_wall: float) -> int:
    """How many (sample, contact) pairs of a trajectory have an open contact: u_j - u_{j+1} <= -delta_j
    for the Hertz contacts, u0 - u_1 <= -delta_a for the actuator spring, u_N <= -delta_w for the
    wall spring (``accuracy.open_contact_fraction``). The same subtractions and comparisons as
    NumPy's (no fast-math: the count is NumPy's, bit for bit), in one pass without temporaries."""
    n_t, n = u.shape
    count = 0
    for i in range(n_t):
        row = u[i]
        for j in range(n - 1):
            count += row[j] - row[j + 1] <= -delta[j]
        count += u0[i] - row[0] <= -delta_actuator
        count += row[n - 1] <= -delta_wall
    return count


# ----------------------------------------------------------------------------------------------
# Excitation and right-hand side (compiled)
# ----------------------------------------------------------------------------------------------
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


def rhs_compiled(chain: Chain, exc: Excitation, model: Model, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
    """One evaluation of the compiled right-hand side (for tests against ``dynamics.make_rhs``)."""
    inv_delta, klin_m, sc = chain_params(chain, model)
    dy = np.empty_like(y, dtype=float)
    rhs(float(t), np.asarray(y, float), dy, np.empty(chain.n_particles - 1), inv_delta, klin_m, sc,
         excitation_params(exc))
    return dy

