"""Every run knows its error: the estimate of a run's velocity error and the policy with which
``integrate.simulate`` meets ``Solver.max_rel_error`` (``simulate_batch`` applies the same
:func:`meet_target` to every chain). docs/numerics.md ("Error estimate") has the measurements
behind every choice.

The measure is the velocity error of the work-precision report, max|v - v_exact| / max|v| over
every sample and particle (``base.rel_velocity_error``). It is estimated from a *companion* run of
the same problem, compared on every sample (the error varies within a step, where the dense
output interpolates, and peaks at a chirp's kinks: a comparison on every 7th or 10th sample
missed 30-80 % of it):

* adaptive methods: the companion at rtol/K and atol/K, K = :data:`COMPANION_FACTOR` (10 for the
  compiled DOP853, 100 for the compiled Radau IIA, whose error falls irregularly with rtol:
  2.9x, 20x, 8.7x per decade measured). With e_c ~ e/K the difference is (1 - 1/K) e, so the
  estimate is K/(K - 1) max|v - v_c| / max|v|. Where the error falls more slowly than rtol (a
  chirp's kinks, open contacts: ~2x per decade) the difference is a smaller part of e (true /
  estimate up to 1.8 measured), so an estimate within CONFIRM_FROM-1 times the target is
  confirmed by a second companion at rtol/K^2 and Aitken's extrapolation of the two differences. A compiled method is its own companion; a SciPy method
  gets the compiled method of its kind (``dop853-numba`` for explicit, ``radau-numba`` for
  implicit: SciPy's DOP853 and Radau algorithms, more accurate at rtol/K than any SciPy method
  at rtol, and 20-100x cheaper than a SciPy run). A looser companion (rtol x 10, cheaper) is not
  used: the error is not proportional enough to rtol to extrapolate from one (measured: 2.1x
  for a decade on a smooth pulse, 2.4x at a chirp's end; a 4.4x underestimate).
* fixed-step methods (``verlet``, ``yoshida4``): Richardson, the same method at steps 2h and 4h,
  e_h = |v_h - v_2h| / (2^p - 1) with the order p measured from the two differences, within
  [1, the method's order], at most 2 under a chirp (at its kinks the error falls only as ~h^2.8,
  hidden at the larger steps by the smooth h^4 error: assuming h^4 underestimated 4.9x), 1 where
  contacts open.

Policy (:func:`meet_target`). Where a contact opens (a Hertz contact or an end spring leaves its
clamp [.]_+), the right-hand side is not smooth and the step control no longer sees the local
error (F0 = 1e-3 N on the paper's chain: 55 % velocity error at rtol 1e-8, 3e-6 at 1e-9):
every adaptive run in which contacts open is first re-run at rtol and atol / GAP_REFINEMENT.
Then, while the estimate exceeds the target, the run is repeated at rtol and atol divided by
10, 100 or 1000 (:func:`refinement_factor`), at most :data:`MAX_REFINEMENTS` times and not below
:data:`RTOL_FLOOR`; a run that cannot reach the target (or whose estimate stops falling: gap
dynamics too sensitive for point-wise accuracy) raises SimulationError naming the fix. A
fixed-step run over its target is refused with the step that would meet it (its step is the
caller's choice). ``max_rel_error = math.inf``: no target, the estimate is recorded (the re-run
where contacts open still happens), nothing fails; ``None``: no estimate, the run as asked.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, actuator_displacement
from ..physics.motion import Model
from .base import Simulation, SimulationError, Solver
from .compiled import open_contacts_count
from .methods import DEFAULT_METHOD, METHODS, STIFF_METHOD

#: the companion of an adaptive run is the problem again at rtol / COMPANION_FACTOR[companion method]:
#: DOP853's error is proportional to rtol (measured: 10.0x per decade on the paper's 30-40 ms scenes),
#: Radau IIA's is not (2.9x, 20x, 8.7x per decade measured on a 4-particle PTFE chain), so its
#: companion runs two decades tighter
COMPANION_FACTOR = {"dop853-numba": 10.0, "radau-numba": 100.0}
#: an estimate above this fraction of the target (and within it) is confirmed by a second companion two
#: decades tighter: at a chirp's kinks and where contacts open the error falls only ~2x per decade of rtol
#: (measured), where the first companion alone underestimates by up to 1.8x
CONFIRM_FROM = 0.3
#: an adaptive run in which contacts open is first re-run at rtol / GAP_REFINEMENT (and atol)
GAP_REFINEMENT = 100.0
#: at most this many refinements after the gap re-run
MAX_REFINEMENTS = 3
#: global error ~ rtol^a with a >= this (measured: 0.77 on 2 ms runs, 1.0 on 30-40 ms runs); sizes a refinement
TOLERANCE_EXPONENT_MIN = 0.75
#: refinement stops here (its companion runs at RTOL_FLOOR / 10 = 1e-13, the work-precision reference)
RTOL_FLOOR = 1e-12
#: order of the fixed-step methods (Richardson)
FIXED_STEP_ORDER = {"verlet": 2, "yoshida4": 4}


def relative_compression(chain: Chain, u: NDArray[np.float64], u0: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n_t, N + 1) relative compressions (delta + du)/delta of the actuator spring, the N - 1
    Hertz contacts and the wall spring (Eqs. 4, 6a, 6b); <= 0 where a contact is open."""
    return np.column_stack((1.0 + (u0 - u[:, 0]) / chain.delta_actuator,
                            1.0 + (u[:, :-1] - u[:, 1:]) / chain.delta,
                            1.0 + u[:, -1] / chain.delta_wall))


def open_contact_fraction(chain: Chain, model: Model, u: NDArray[np.float64], u0: NDArray[np.float64]) -> float:
    """Fraction of (sample, contact) pairs with an open contact, over the N + 1 contacts of
    :func:`relative_compression`; 0 for the linear model (no clamp)."""
    if model.contact != "hertz":
        return 0.0
    n_open = open_contacts_count(np.ascontiguousarray(u, dtype=np.float64), np.ascontiguousarray(u0, dtype=np.float64),
                                 np.ascontiguousarray(chain.delta, dtype=np.float64), float(chain.delta_actuator),
                                 float(chain.delta_wall))
    return n_open / (u.shape[0] * (u.shape[1] + 1))


def companion_method(method: str) -> str:
    """The method of an adaptive run's companion: a compiled method itself, else the compiled
    method of the SciPy method's kind."""
    spec = METHODS[method]
    if spec.compiled:
        return method
    return STIFF_METHOD if spec.kind == "implicit" else DEFAULT_METHOD


def scaled_difference(v: NDArray[np.float64], v_c: NDArray[np.float64], stride: int = 1) -> float:
    """max |v - v_c| / max |v| on the companion's samples (every ``stride``-th sample of v)."""
    scale = float(np.max(np.abs(v)))
    diff = float(np.max(np.abs(v[::stride][:v_c.shape[0]] - v_c)))
    if scale > 0:
        return diff / scale
    return 0.0 if diff == 0 else math.inf


def companion_grid(n_t: int, dt_sample_s: float, stride: int) -> tuple[float, float]:
    """(dt, duration) of a companion that samples every ``stride``-th point of a run's grid."""
    n_c = (n_t - 1) // stride
    return stride * dt_sample_s, n_c * stride * dt_sample_s


def refinement_factor(estimate: float, target: float) -> float:
    """10, 100 or 1000: the decade by which to tighten rtol and atol so that an error ~ rtol^a
    (a >= TOLERANCE_EXPONENT_MIN) falls below half the target."""
    need = 2.0 * (estimate / target) ** (1.0 / TOLERANCE_EXPONENT_MIN)
    return 10.0 ** min(3, max(1, math.ceil(math.log10(need))))


def tighter(solver: Solver, factor: float) -> Solver:
    """The same solver with rtol and atol divided by ``factor`` (rtol not below RTOL_FLOOR)."""
    factor = max(1.0, min(factor, solver.rtol / RTOL_FLOOR))
    # 12 significant digits: 1e-8 / 10 is 1e-09, not 9.999999999999999e-10
    return replace(solver, rtol=float(f"{solver.rtol / factor:.12g}"), atol=float(f"{solver.atol / factor:.12g}"))


@dataclass(frozen=True)
class Run:
    """One integration as the policy sees it: the velocities of every particle on the run's
    grid, the fraction of open contact-samples (NaN for a companion) and the method's result
    (a ``Simulation``, or the place of a row in a batch)."""

    v: NDArray[np.float64]
    open_fraction: float
    result: Any = None


#: (solver, duration_s, companion) -> Run: how the policy integrates (``simulate``: one call of
#: the method; ``simulate_batch``: rows of batched runs)
Runner = Callable[[Solver, float, bool], Run]


@dataclass(frozen=True)
class Outcome:
    """What :func:`meet_target` returns: the run to keep, its solver, the error estimate, how
    it was made and the refinements that led there."""

    run: Run
    solver: Solver
    estimate: float
    how: str
    steps: tuple[str, ...]


def _companion(runner: Runner, solver: Solver, duration_s: float, method: str) -> Run:
    try:
        return runner(solver, duration_s, True)
    except SimulationError as err:
        raise SimulationError(f"error estimate of the {method} run: its companion ({solver.method} at rtol = "
                              f"{solver.rtol:g}, atol = {solver.atol:g}) failed: {err}") from err


def _richardson(runner: Runner, run: Run, solver: Solver, chirp: bool) -> tuple[float, str, float]:
    """(estimate, how, order) of a fixed-step run of step h: the same method at steps 2h and 4h.
    The differences d1 = |v_h - v_2h|, d2 = |v_h - v_4h| of an error C h^p give
    d2/d1 = 2^p + 1, so the order is measured, p = log2(d2/d1 - 1), taken within [1, the method's];
    under a chirp at most 2: at its kinks the error falls only as ~h^2.8 (Yoshida-4, measured), a
    part that the smooth h^4 error hides at steps 2h and 4h (assuming h^4 underestimated 4.9x);
    1 where contacts open or the 4h run fails (unstable). The estimate is d1 / (2^p - 1)."""
    n_intervals = run.v.shape[0] - 1
    h = float(run.result.extra["dt_s"])
    per_sample = int(round(solver.dt_sample_s / h))
    stride2 = 2 // math.gcd(per_sample, 2)  # samples per companion sample, so that 2h (4h) fits it
    stride4 = 4 // math.gcd(per_sample, 4)
    if stride2 > n_intervals:
        raise SimulationError(f"{solver.method}: a record of one sampling interval with an odd number of steps has "
                              "no room for the Richardson estimate (step 2h). Fix: a longer duration_s or an even "
                              "number of steps per dt_sample_s")

    def companion(factor: int, stride: int) -> NDArray[np.float64]:
        dt_c, dur_c = companion_grid(run.v.shape[0], solver.dt_sample_s, stride)
        return _companion(runner, replace(solver, fixed_step_s=factor * h, dt_sample_s=dt_c), dur_c, solver.method).v

    v2 = companion(2, stride2)
    d1 = scaled_difference(run.v, v2, stride2)
    order = 1.0
    if run.open_fraction == 0 and stride4 <= n_intervals and d1 > 0:
        try:
            d2 = scaled_difference(run.v, companion(4, stride4), stride4)
            d1_coarse = scaled_difference(run.v, v2[:: stride4 // stride2], stride4)
            ratio = d2 / d1_coarse - 1.0 if d1_coarse > 0 else 0.0
            cap = min(FIXED_STEP_ORDER[solver.method], 2) if chirp else FIXED_STEP_ORDER[solver.method]
            order = min(float(cap), max(1.0, math.log2(ratio))) if ratio > 2 else 1.0
        except SimulationError:  # the 4h run is unstable: no measured order, take the lowest
            order = 1.0
    how = (f"Richardson: {solver.method} at steps 2h and 4h (h = {h:.3g} s), measured order p = {order:.2g}: "
           f"estimate = max|v_h - v_2h| / max|v_h| / (2^p - 1)")
    return d1 / (2.0**order - 1.0), how, order


def _judge(runner: Runner, run: Run, solver: Solver, duration_s: float, target: float) -> tuple[float, str, bool]:
    """(estimate, how, accepted) for an adaptive run of ``solver``: the companion at rtol/K and
    atol/K, and near the target a second one at rtol/K^2 (module docstring)."""
    name = companion_method(solver.method)
    k = COMPANION_FACTOR[name]

    def difference(factor: float) -> float:
        comp = replace(solver, method=name, rtol=solver.rtol / factor, atol=solver.atol / factor)
        return scaled_difference(run.v, _companion(runner, comp, duration_s, solver.method).v)

    d1 = difference(k)
    est = k / (k - 1.0) * d1
    how = (f"companion run {name} at rtol/{k:g} = {solver.rtol / k:.3g}: estimate = {k:g}/{k - 1:g} "
           "max|v - v_c| / max|v|")
    if name == DEFAULT_METHOD and CONFIRM_FROM * target < est <= target:
        d2 = difference(k * k)
        # the errors e, e/rho, e/rho^2 of runs at rtol, rtol/k, rtol/k^2 give d1 = e (1 - 1/rho) and
        # d2 = e (1 - 1/rho^2), so e = d1^2 / (2 d1 - d2) (Aitken); rho <= ~1 (no convergence): infinite
        aitken = d1 * d1 / (2.0 * d1 - d2) if 2.0 * d1 - d2 > 0.1 * d1 else math.inf
        est = max(est, k * k / (k * k - 1.0) * d2, aitken)
        how += (f"; near the target, a second companion at rtol/{k * k:g} and the extrapolation "
                f"d1^2 / (2 d1 - d2) of the two differences (the error may fall less than {k:g}x per decade)")
    return est, how, est <= target


def meet_target(runner: Runner, solver: Solver, duration_s: float, refine_gaps: bool = True,
                chirp: bool = False) -> Outcome:
    """Run ``solver.method`` (a registered method, already routed) through ``runner`` and meet
    ``solver.max_rel_error`` by the policy of the module docstring (``chirp``: the drive has
    kinks, which bound a fixed-step method's order by 2)."""
    spec = METHODS[solver.method]
    run = runner(solver, duration_s, False)
    target = solver.max_rel_error
    if target is None:
        return Outcome(run, solver, math.nan, "not estimated (solver.max_rel_error = None)", ())
    if spec.kind == "symplectic":
        est, how, p = _richardson(runner, run, solver, chirp)
        if est > target:
            h = float(run.result.extra["dt_s"])
            h_fix = h * (target / est) ** (1 / p) / 2  # error ~ h^p, with a factor 2 to spare
            raise SimulationError(
                f"{solver.method} with fixed_step_s = {h:.3g} s: estimated velocity error {est:.3g} > "
                f"solver.max_rel_error = {target:g} ({how}). Fix: solver.fixed_step_s <= {h_fix:.3g} s, or an "
                f"adaptive method ('auto' or 'dop853-numba'), or solver.max_rel_error >= {est:.2g}")
        return Outcome(run, solver, est, how, ())
    steps: list[str] = []
    current = solver
    if refine_gaps and run.open_fraction > 0 and solver.rtol > RTOL_FLOOR:
        current = tighter(solver, GAP_REFINEMENT)
        steps.append(f"contacts open ({run.open_fraction:.1%} of contact-samples): re-run at rtol = {current.rtol:g}")
        run = runner(current, duration_s, False)
    history: list[tuple[float, float]] = []
    while True:
        est, how, ok = _judge(runner, run, current, duration_s, target)
        history.append((current.rtol, est))
        if ok:
            return Outcome(run, current, est, how, tuple(steps))
        floor = current.rtol <= RTOL_FLOOR * (1 + 1e-9)
        stalled = len(history) > 1 and est > history[-2][1] / 2
        if len(history) > MAX_REFINEMENTS or floor or stalled:
            why = ("the estimate stopped falling with the tolerance" if stalled else
                   f"rtol reached {current.rtol:g}" if floor else f"{MAX_REFINEMENTS} refinements")
            tried = ", ".join(f"{e:.2g} at rtol {r:g}" for r, e in history)
            gaps = (f"; contacts open in {run.open_fraction:.1%} of contact-samples: gap events make the trajectory "
                    "sensitive, point-wise accuracy may be out of reach (reduce the drive or raise precompression_N "
                    "to keep contacts closed)") if run.open_fraction > 0 else ""
            raise SimulationError(
                f"{solver.method}: estimated velocity error {est:.3g} > solver.max_rel_error = {target:g} after "
                f"refining ({why}; estimates {tried}){gaps}. Fix: solver.max_rel_error >= {est:.2g} if this error "
                f"is acceptable (it is recorded), or another method ('radau-numba' for stiff problems, "
                f"'dop853-numba' otherwise), or solver.rtol/atol below {current.rtol:g}")
        current = tighter(current, refinement_factor(est, target))
        steps.append(f"estimate {est:.2g} > max_rel_error {target:g}: re-run at rtol = {current.rtol:g}")
        run = runner(current, duration_s, False)


def screen_open_contacts(chain: Chain, exc: Excitation, model: Model, t: NDArray[np.float64],
                         v: NDArray[np.float64]) -> bool:
    """Whether a contact may have opened in a run of which only the velocities v (n_t, N) of
    every particle are known (``simulate_batch``): displacements by the trapezoidal rule, with a
    margin of twice its error bound (dt^2/12) 2 max|d(v_j - v_{j+1})/dt| per contact
    (Euler-Maclaurin). True is conservative (the chain is then checked on its full run)."""
    if model.contact != "hertz":
        return False
    dt = float(t[1] - t[0])
    u = np.zeros_like(v)
    u[1:] = np.cumsum(0.5 * dt * (v[1:] + v[:-1]), axis=0)
    z = relative_compression(chain, u, actuator_displacement(exc, t))
    rel = np.column_stack((-v[:, 0], v[:, :-1] - v[:, 1:], v[:, -1]))  # d/dt of each compression, times delta
    delta = np.r_[chain.delta_actuator, chain.delta, chain.delta_wall]
    margin = 4.0 * dt**2 / 12.0 * np.max(np.abs(np.diff(rel, axis=0)), axis=0) / dt / delta
    return bool(np.any(z.min(axis=0) <= margin))
