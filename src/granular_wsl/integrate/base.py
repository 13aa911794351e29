"""What every integration method shares: the settings (:class:`Solver`), the result
(:class:`Simulation`), the error (:class:`SimulationError`), the sampling grid, the absolute
tolerances relative to the drive scale and the checks of a run's drive against its record
(:func:`check_record`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, GaussianPulse, drive_max_frequency_hz
from ..physics.motion import velocity_scale
from .methods import FIXED_STEP_METHODS


class SimulationError(RuntimeError):
    """The integrator failed or produced non-finite values; no output is written."""


#: the accuracy target of every run unless the solver says otherwise (``Solver.max_rel_error``)
DEFAULT_MAX_REL_ERROR = 1e-6


@dataclass(frozen=True)
class Solver:
    """Integrator settings. ``rtol`` is relative; ``atol`` is relative to the drive scale:
    the absolute tolerance is atol*A on displacements and atol*A*omega_max on velocities, with A
    the actuator amplitude and omega_max the highest linear eigenfrequency (rad/s).

    ``method`` defaults to ``dop853-numba``, the compiled DOP853 (``integrate.methods.DEFAULT_METHOD``).

    ``max_rel_error`` is the accuracy target of the run: the estimated velocity error
    max|v - v_exact| / max|v| (``integrate.accuracy``; the measure of the work-precision report)
    must not exceed it. ``integrate.simulate`` estimates the error of every run, refines a run
    whose estimate exceeds the target (adaptive methods: tighter rtol and atol) or raises
    SimulationError naming the fix (fixed-step methods, or when refining does not converge).
    ``math.inf``: no target, the error is estimated and recorded, nothing is refined for it (the
    re-run where contacts open still happens) and nothing fails. ``None``: no estimate at all,
    the run as asked (for studies that measure the error themselves against a
    reference, such as the work-precision report)."""

    method: str = "dop853-numba"
    rtol: float = 1e-8
    atol: float = 1e-8
    dt_sample_s: float = 1e-6
    max_step_s: float = math.inf
    fixed_step_s: float | None = None  # step of the symplectic methods (rtol/atol unused there)
    max_rel_error: float | None = DEFAULT_MAX_REL_ERROR

    def __post_init__(self) -> None:
        for n in ("rtol", "atol", "dt_sample_s"):
            v = getattr(self, n)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"solver.{n} must be positive and finite, got {v!r}")
        e = self.max_rel_error
        if e is not None and not (isinstance(e, (int, float)) and e > 0):  # NaN fails e > 0
            raise ValueError(f"solver.max_rel_error must be a number > 0 (math.inf: estimate only; None: no "
                             f"estimate), got {e!r}. Fix: e.g. 1e-6, the default")
        if self.fixed_step_s is not None and not (self.fixed_step_s > 0 and math.isfinite(self.fixed_step_s)):
            raise ValueError(f"solver.fixed_step_s must be positive and finite, got {self.fixed_step_s!r}")
        if self.method in FIXED_STEP_METHODS and self.fixed_step_s is None:
            raise ValueError(f"solver.method = {self.method!r} is a fixed-step method: set solver.fixed_step_s "
                             "(e.g. 2.5e-07 s; results/benchmarks/work_precision.csv lists the error per step)")

    @classmethod
    def from_config(cls, s: Mapping[str, Any]) -> Solver:
        """From the config's ``solver`` section (schema: workflow/schemas/solver.schema.yaml)."""
        fixed = s.get("fixed_step_s")
        return cls(method=str(s["method"]), rtol=float(s["rtol"]), atol=float(s["atol"]),
                   dt_sample_s=float(s["dt_sample_s"]), fixed_step_s=None if fixed is None else float(fixed),
                   max_rel_error=float(s.get("max_rel_error", DEFAULT_MAX_REL_ERROR)))


@dataclass
class Simulation:
    """A solved trajectory sampled on the uniform grid t (s), with what it was asked and what
    it achieved: ``solver``, ``rtol``, ``atol`` of the run returned (after any refinement),
    ``routing`` (which method ran and why, refinements included), and the accuracy record of
    ``integrate.accuracy`` (``error_estimate`` ... ``open_contact_fraction``; :meth:`accuracy`)."""

    t: NDArray[np.float64]
    u: NDArray[np.float64]  # (n_t, N) m
    v: NDArray[np.float64]  # (n_t, N) m/s
    u0: NDArray[np.float64]  # (n_t,) m
    f_wall: NDArray[np.float64]  # (n_t,) dynamic force on the wall sensor, N
    solver: str
    rtol: float
    atol: float
    n_steps: int
    n_rhs: int
    wall_time_s: float
    extra: dict = field(default_factory=dict)
    routing: str = ""  # which method ran and why (``integrate.simulate``)
    error_estimate: float = math.nan  # estimated max|v - v_exact| / max|v| of this trajectory
    error_method: str = ""  # how it was estimated (``integrate.accuracy``)
    max_rel_error: float | None = None  # the target it was checked against (None: not estimated)
    refinement: str = ""  # what was re-run to meet the target ("" if nothing)
    n_refinements: int = 0
    open_contact_fraction: float = math.nan  # contact-samples with an open contact (Hertz and end springs)
    rtol_requested: float = math.nan  # the solver's rtol and atol before any refinement
    atol_requested: float = math.nan

    def accuracy(self) -> dict[str, Any]:
        """The accuracy record as flat attributes (HDF5-ready: a missing target is NaN)."""
        return {"error_estimate": float(self.error_estimate), "error_method": self.error_method,
                "max_rel_error": math.nan if self.max_rel_error is None else float(self.max_rel_error),
                "refinement": self.refinement, "n_refinements": int(self.n_refinements),
                "open_contact_fraction": float(self.open_contact_fraction),
                "rtol_requested": float(self.rtol_requested), "atol_requested": float(self.atol_requested)}


def check_sampling(duration_s: float, dt_sample_s: float) -> None:
    """A positive finite duration at least one sampling step long, else ValueError with the fix."""
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
    if dt_sample_s > duration_s:
        raise ValueError(f"solver.dt_sample_s = {dt_sample_s!r} s is longer than duration_s = {duration_s!r} s: the "
                         "record would hold a single sample. Fix: a sampling step below the duration (the paper's: "
                         "1e-6 s) or a longer duration_s")


def sample_grid(duration_s: float, dt_sample_s: float) -> tuple[int, NDArray[np.float64]]:
    """(n_t, t): the uniform sampling grid 0, dt, ..., duration (s) every method writes onto."""
    check_sampling(duration_s, dt_sample_s)
    n_t = int(round(duration_s / dt_sample_s)) + 1
    return n_t, np.arange(n_t) * dt_sample_s


def atol_vector(chain: Chain, exc: Excitation, solver: Solver,
                scale: tuple[float, float] | None = None) -> NDArray[np.float64]:
    """Absolute tolerances of every adaptive method: atol*A (u) and atol*A*omega_max (v).

    ``scale`` = (A, omega_max) from ``physics.motion.velocity_scale`` if already computed."""
    n = chain.n_particles
    A, omega_max = velocity_scale(chain, exc) if scale is None else scale
    return np.concatenate((np.full(n, solver.atol * A), np.full(n, solver.atol * A * omega_max)))



def check_record(exc: Excitation, dt_sample_s: float, duration_s: float) -> None:
    """The drive fits the record ``integrate.simulate`` is asked for, else ValueError with the fix:
    a record of at least one sampling step (:func:`check_sampling`), the drive's top frequency (``excitation.drive_max_frequency_hz``) below the sampling Nyquist
    frequency 1/(2 dt_sample_s) (above it the sampled velocities alias), and a Gaussian pulse
    over by the end of the record (``GaussianPulse.end_s`` <= duration_s)."""
    check_sampling(duration_s, dt_sample_s)
    f_drive = drive_max_frequency_hz(exc)
    nyquist = 0.5 / dt_sample_s
    if f_drive > nyquist:
        raise ValueError(f"the {exc.kind} drive reaches {f_drive:.6g} Hz, above the Nyquist frequency {nyquist:.6g} Hz "
                         f"of solver.dt_sample_s = {dt_sample_s!r} s: the sampled record would alias it. Fix: "
                         f"solver.dt_sample_s <= {0.5 / f_drive:.3g} s, or a lower drive frequency")
    if isinstance(exc, GaussianPulse) and exc.end_s > duration_s * (1 + 1e-12):
        raise ValueError(f"the Gaussian pulse (delay_s = centre t0 = {exc.t0_s:.6g} s, fwhm_s = {exc.fwhm_s:.6g} s) "
                         f"lasts until t0 + 2 FWHM = {exc.end_s:.6g} s, after the record ends (duration_s = "
                         f"{duration_s:.6g} s). Fix: duration_s >= {exc.end_s:.6g} s, or a shorter fwhm_s or delay_s")
