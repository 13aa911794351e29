"""Stiffness of Eq. (4)-(6) for an explicit method, from the linearised spectrum (Eq. 5 with
damping), and the routing of ``solver.method = "auto"``: the compiled DOP853 for non-stiff
problems, the L-stable Radau IIA for stiff ones. An explicit method asked for on a stiff
problem is refused with the fix (``integrate.simulate``)."""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable, Hashable, TypeVar

import numpy as np
import scipy
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, drive_max_frequency_hz
from ..physics.linear import tridiagonal_stiffness
from ..physics.motion import Model, velocity_scale
from . import tableau
from .base import SimulationError, Solver
from .methods import DEFAULT_METHOD, EXPLICIT_METHODS, STIFF_METHOD
from .tableau import N_STAGES

# Stability limits of the explicit DOP853 stability polynomial (computed by
# ``dop853_stability_limits``): real-axis interval [-R_REAL, 0], imaginary-axis [-i R_IMAG, i R_IMAG].
R_REAL_DOP853 = 6.4


R_IMAG_DOP853 = 5.9


#: an explicit method is "stiff" here when stability, not accuracy, would set its step by more than
#: this factor. Measured: at ratio 9 (k_wall = 1e12 N/m) DOP853's error control holds the step at the
#: stability boundary and the wall mode rings spuriously (10 % velocity error at rtol 1e-8), so the
#: limit is 2, not the textbook 10.
STIFFNESS_RATIO_LIMIT = 2.0


#: DOP853 accuracy step: h * omega ~ C_ACC * rtol^(1/8) (measured on the paper's chain: rtol 1e-8 ->
#: h = 7.7 us at omega_max = 1.33e5 rad/s, i.e. h omega = 1.0)
C_ACC = 10.0


@dataclass(frozen=True)
class StiffnessInfo:
    """Linearised spectrum of Eq. (4)-(6) with damping, against the step DOP853 needs for accuracy."""

    omega_max_rad_s: float  # highest undamped linear eigenfrequency
    damping_rate_per_s: float  # 1/tau (0 undamped)
    lambda_max_abs_per_s: float  # largest |eigenvalue| of the first-order linearised system
    omega_accuracy_rad_s: float  # fastest motion that must be resolved (excited modes / drive)
    h_stability_s: float  # largest stable explicit DOP853 step
    h_accuracy_s: float  # step DOP853 needs for accuracy at rtol
    stiffness_ratio: float  # h_accuracy / h_stability (> STIFFNESS_RATIO_LIMIT: stiff)

    @property
    def stiff(self) -> bool:
        return self.stiffness_ratio > STIFFNESS_RATIO_LIMIT


T = TypeVar("T")
_MEMO: OrderedDict[Hashable, object] = OrderedDict()
MEMO_SIZE = 4096  # entries (a few hundred bytes each)


def memo(key: Hashable, compute: Callable[[], T]) -> T:
    """``compute()`` once per ``key`` (least recently used entries dropped beyond MEMO_SIZE)."""
    if key in _MEMO:
        _MEMO.move_to_end(key)
        return _MEMO[key]  # type: ignore[return-value]
    value = _MEMO[key] = compute()
    if len(_MEMO) > MEMO_SIZE:
        _MEMO.popitem(last=False)
    return value


def chain_key(chain: Chain) -> tuple:
    """What the linearised spectrum of a chain depends on (its Hertz coefficients, mass, F0 and end
    springs), hashable: equal keys, equal spectra."""
    return (np.asarray(chain.beta, dtype=np.float64).tobytes(), chain.mass, chain.precompression_N,
            chain.k_actuator, chain.k_wall)


def linear_omegas(chain: Chain) -> NDArray[np.float64]:
    """The undamped linear eigenfrequencies of Eq. (5) (rad/s, ascending): the eigenvalues alone of
    the tridiagonal K/m of ``physics.linear`` (LAPACK dsterf, no mode shapes), once per chain.
    ValueError if one is not positive, as ``physics.linear.eigenmodes``."""
    def compute() -> NDArray[np.float64]:
        diag, off = tridiagonal_stiffness(chain)
        lam, info = scipy.linalg.lapack.dsterf(diag, off)
        if info != 0 or np.any(lam <= 0):
            raise ValueError(f"chain {chain.name!r}: non-positive stiffness eigenvalue {lam.min():g}; "
                             "the linearised chain is not stable (check k_a, k_e and the angles)")
        om = np.sqrt(lam / chain.mass)
        om.flags.writeable = False
        return om
    return memo(("omegas", chain_key(chain)), compute)


def cached_velocity_scale(chain: Chain, exc: Excitation) -> tuple[float, float]:
    """``physics.motion.velocity_scale`` (A, omega_max), omega_max computed once per chain (the same
    bisection, so the same number bit for bit)."""
    omega_max = memo(("omega_max", chain_key(chain)), lambda: velocity_scale(chain, exc)[1])
    return exc.displacement_scale_m(omega_max), omega_max


def stiffness_info(chain: Chain, model: Model, exc: Excitation, rtol: float) -> StiffnessInfo:
    """Stiffness of the problem for an explicit method, from the linearised spectrum (Eq. 5).

    Each linear mode omega_k with damping rate gamma = 1/tau has eigenvalues
    lambda = -gamma/2 +- sqrt(gamma^2/4 - omega_k^2): a damped oscillation (|lambda| = omega_k)
    or, when overdamped, a fast real decay |lambda| ~ gamma. The explicit DOP853 step is stable
    for h |lambda| <= 6.4 on the real axis and 5.97 on the imaginary axis
    (:func:`dop853_stability_limits`). Accuracy needs
    h omega_acc ~ C_ACC rtol^(1/8), with omega_acc the fastest *excited* motion: underdamped
    modes up to 3x the top drive frequency (modes far above the drive band respond only
    quasi-statically, with tiny amplitude) or the drive itself; every underdamped mode for a
    broadband excitation (``Excitation.broadband``: an initial velocity reaches them all).
    """
    key = ("info", chain_key(chain), model.damping_tau_s, drive_max_frequency_hz(exc), exc.broadband, rtol)
    return memo(key, lambda: _stiffness_info(linear_omegas(chain), model, exc, rtol))


def _stiffness_info(om: NDArray[np.float64], model: Model, exc: Excitation, rtol: float) -> StiffnessInfo:
    gamma = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    disc = gamma**2 / 4 - om**2
    under = disc < 0
    lam_re = np.where(under, -gamma / 2, -gamma / 2 - np.sqrt(np.maximum(disc, 0.0)))
    lam_im = np.where(under, np.sqrt(np.maximum(-disc, 0.0)), 0.0)
    lam_abs = np.hypot(lam_re, lam_im)
    radius = np.where(np.abs(lam_re) >= lam_im, R_REAL_DOP853, R_IMAG_DOP853)
    h_stab = float(np.min(radius / lam_abs))
    w_drive = 2 * np.pi * drive_max_frequency_hz(exc)
    w_modes = om[under] if exc.broadband else om[under & (om <= 3 * w_drive)]
    w_acc = float(max(w_modes.max() if w_modes.size else 0.0, w_drive))
    h_acc = C_ACC * rtol ** (1 / 8) / w_acc
    return StiffnessInfo(omega_max_rad_s=float(om.max()), damping_rate_per_s=gamma,
                         lambda_max_abs_per_s=float(lam_abs.max()), omega_accuracy_rad_s=w_acc,
                         h_stability_s=h_stab, h_accuracy_s=h_acc, stiffness_ratio=h_acc / h_stab)


def choose_method(chain: Chain, model: Model, exc: Excitation, solver: Solver, duration_s: float,
                  max_explicit_steps: float = 5e6, strict: bool = False) -> tuple[str, StiffnessInfo, str]:
    """(method, info, reason): the integrator for this problem.

    ``solver.method == "auto"``: the compiled DOP853 unless the problem is stiff
    (stiffness_ratio > STIFFNESS_RATIO_LIMIT), then the L-stable Radau IIA (``radau-numba``). An
    explicitly requested explicit method is kept on a stiff problem while its stability-limited
    step count stays below ``max_explicit_steps`` (``strict``: not at all, as in the pipeline's
    scenes, where an explicit method held at its stability limit can ring spuriously, see the
    stability suite's stiff-wall case); otherwise SimulationError says what to use instead.
    """
    info = stiffness_info(chain, model, exc, solver.rtol)
    explicit_steps = duration_s / min(info.h_stability_s, info.h_accuracy_s)
    if solver.method == "auto":
        if info.stiff:
            return STIFF_METHOD, info, (f"stiff: stiffness ratio {info.stiffness_ratio:.3g} > {STIFFNESS_RATIO_LIMIT:g} "
                                        f"(|lambda|max = {info.lambda_max_abs_per_s:.3g}/s)")
        return DEFAULT_METHOD, info, f"non-stiff: stiffness ratio {info.stiffness_ratio:.3g}"
    explicit = solver.method in EXPLICIT_METHODS
    if explicit and info.stiff and (strict or explicit_steps > max_explicit_steps):
        raise SimulationError(
            f"solver.method = {solver.method!r} is explicit but the problem is stiff (stiffness ratio "
            f"{info.stiffness_ratio:.3g} > {STIFFNESS_RATIO_LIMIT:g}, stable step {info.h_stability_s:.3g} s -> "
            f"~{explicit_steps:.3g} steps). Fix: set solver.method to 'radau-numba' (or 'Radau', or 'auto' "
            "to route automatically)")
    return solver.method, info, "as requested"


def dop853_stability_limits(step: float = 1e-3) -> tuple[float, float]:
    """(real, imaginary) extent of the stability region of DOP853's 12-stage method:
    the first x > 0 with |R(-x)| > 1 and the first y > 0 with |R(iy)| > 1, where
    R(z) = 1 + z b^T (I - z A)^{-1} 1 is the stability function of the tableau."""
    A = tableau.TABLEAU_A[:N_STAGES, :N_STAGES]
    b = tableau.TABLEAU_B
    one = np.ones(N_STAGES)

    def R(z: complex) -> complex:
        return 1 + z * b @ np.linalg.solve(np.eye(N_STAGES) - z * A, one)

    grid = np.arange(step, 10.0, step)
    x = next(v for v in grid if abs(R(-v)) > 1)
    y = next(v for v in grid if abs(R(1j * v)) > 1 + 1e-12)
    return float(x), float(y)

