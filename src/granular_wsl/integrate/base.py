"""What every integration method shares: the settings (:class:`Solver`), what a run stores
(:class:`Save`), the result (:class:`Simulation`), the error (:class:`SimulationError`), the
sampling grid, the absolute tolerances relative to the drive scale and the checks of a run's
drive against its record (:func:`check_record`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, GaussianPulse, drive_max_frequency_hz
from ..physics.motion import Model, contact_forces, particle_positions, velocity_scale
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
    particles: NDArray[np.int64] | None = None  # columns of u and v (``Save``); None: every particle
    energy: NDArray[np.float64] | None = None  # (n_t, N) J per particle, if ``Save(energy=True)``

    def contact_forces(self, chain: Chain, model: Model) -> NDArray[np.float64]:
        """Dynamic force in every contact of ``chain`` (the chain simulated) at the samples, N,
        (n_t, N-1), compression positive (``physics.motion.contact_forces``, Eq. 4 or 5 as
        ``model``); needs the displacements of every particle (a run saved with ``Save(particles=None)``)."""
        return contact_forces(chain, self._all_u("contact_forces"), model)

    def positions(self, chain: Chain, radius_m: float) -> NDArray[np.float64]:
        """Particle centres along the chain at the samples, m, particle 1 at 0 at rest
        (``physics.motion.particle_positions``; ``radius_m``: the cylinders' radius)."""
        return particle_positions(chain, radius_m, self._all_u("positions"))

    def _all_u(self, what: str) -> NDArray[np.float64]:
        if self.particles is not None or self.u.shape[1] == 0:
            raise ValueError(f"Simulation.{what}: the run stored u of particles {self.particles} only (or no u); "
                             "run it with save=Save(particles=None, variables=('u', 'v'))")
        return self.u

    def accuracy(self) -> dict[str, Any]:
        """The accuracy record as flat attributes (HDF5-ready: a missing target is NaN)."""
        return {"error_estimate": float(self.error_estimate), "error_method": self.error_method,
                "max_rel_error": math.nan if self.max_rel_error is None else float(self.max_rel_error),
                "refinement": self.refinement, "n_refinements": int(self.n_refinements),
                "open_contact_fraction": float(self.open_contact_fraction),
                "rtol_requested": float(self.rtol_requested), "atol_requested": float(self.atol_requested)}


VARIABLES = ("u", "v")


@dataclass(frozen=True)
class Save:
    """What a run stores, in the manner of diffrax's ``SaveAt`` (``simulate(..., save=)``,
    ``simulate_batch(..., save=)``). Default: u and v of every particle on every sample.

    * ``particles``: the 0-based particles whose u and v are stored (their order is the columns'),
      None for all; ``Simulation.particles`` names them.
    * ``variables``: which of "u" (displacements) and "v" (velocities); the one left out is an
      array with no columns.
    * ``every``: keep every k-th sample of the ``dt_sample_s`` grid, t = 0, k dt, 2k dt, ... (the
      values equal those of the full grid, bit for bit: the steps are the same).
    * ``energy``: also the energy of every particle on the kept samples (J; ``Simulation.energy``,
      (n_t, N)): m v_i^2 / 2, half the potential of each of its contacts and its whole end spring,
      so that the sum over the particles is ``physics.energy.energy`` of the run. The compiled
      DOP853 computes it as it runs, without storing u and v.

    The wall force ``Simulation.f_wall`` and the drive ``u0`` are always kept (on the kept samples).
    """

    particles: tuple[int, ...] | None = None
    variables: tuple[str, ...] = VARIABLES
    every: int = 1
    energy: bool = False

    def __post_init__(self) -> None:
        if self.particles is not None:
            parts = tuple(self.particles)
            if not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool) for i in parts) or not parts:
                raise ValueError(f"save.particles must be a non-empty sequence of particle indices (0-based) "
                                 f"or None for all, got {self.particles!r}")
            if len(set(parts)) != len(parts):
                raise ValueError(f"save.particles lists a particle twice: {self.particles!r}")
            object.__setattr__(self, "particles", tuple(int(i) for i in parts))
        variables = (self.variables,) if isinstance(self.variables, str) else tuple(self.variables)
        if not set(variables) <= set(VARIABLES) or len(set(variables)) != len(variables):
            raise ValueError(f"save.variables must be a subset of {VARIABLES}, got {self.variables!r}")
        object.__setattr__(self, "variables", tuple(v for v in VARIABLES if v in variables))
        if not (isinstance(self.every, (int, np.integer)) and not isinstance(self.every, bool) and self.every >= 1):
            raise ValueError(f"save.every must be a positive integer (keep every k-th sample), got {self.every!r}")
        object.__setattr__(self, "every", int(self.every))
        if not isinstance(self.energy, (bool, np.bool_)):
            raise ValueError(f"save.energy must be True or False, got {self.energy!r}")
        object.__setattr__(self, "energy", bool(self.energy))

    def particle_indices(self, n_particles: int) -> NDArray[np.int64]:
        """The saved particles of a chain of ``n_particles``; ValueError naming any out of range."""
        if self.particles is None:
            return np.arange(n_particles, dtype=np.int64)
        idx = np.asarray(self.particles, dtype=np.int64)
        bad = idx[(idx < 0) | (idx >= n_particles)]
        if bad.size:
            raise ValueError(f"save.particles: particle {int(bad[0])} does not exist in a chain of {n_particles} "
                             f"particles (0-based indices 0..{n_particles - 1})")
        return idx

    def arrays(self, n_particles: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(particles whose u is stored, particles whose v is stored)."""
        idx = self.particle_indices(n_particles)
        none = np.empty(0, dtype=np.int64)
        return (idx if "u" in self.variables else none), (idx if "v" in self.variables else none)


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


def apply_save(sim: Simulation, save: Save, chain: Chain, model: Model) -> Simulation:
    """A run on every sample, with the velocities of every particle (and their displacements where
    ``save`` asks for u, or for the energy and the run did not compute it), reduced to what
    ``save`` asks for. An energy the run computed as it went (``Simulation.energy``, the compiled
    DOP853) is kept, on the kept samples; else it is computed from u and v
    (:func:`particle_energy`)."""
    idx = save.particle_indices(chain.n_particles)
    k = save.every
    u, v = sim.u[::k], sim.v[::k]
    none = np.empty((v.shape[0], 0))
    u0 = np.ascontiguousarray(sim.u0[::k])
    energy = None
    if save.energy:
        energy = (np.ascontiguousarray(sim.energy[::k]) if sim.energy is not None
                  else particle_energy(chain, model, u, v, u0))
    return replace(sim, t=np.ascontiguousarray(sim.t[::k]),
                   u=np.ascontiguousarray(u[:, idx]) if "u" in save.variables else none,
                   v=np.ascontiguousarray(v[:, idx]) if "v" in save.variables else none, u0=u0,
                   f_wall=np.ascontiguousarray(sim.f_wall[::k]),
                   particles=None if save.particles is None else idx, energy=energy)


def particle_energy(chain: Chain, model: Model, u: NDArray[np.float64], v: NDArray[np.float64],
                    u0: NDArray[np.float64]) -> NDArray[np.float64]:
    """The energy of each particle (n_t, N), J: m v_i^2 / 2, half the potential of each of its
    contacts and the whole of its end spring, the potentials of ``physics.energy.energy`` (whose
    H(t) is the sum over the particles). ``Save(energy=True)`` of a method that does not compute
    it as it runs."""
    e = 0.5 * chain.mass * v**2
    du = u[:, :-1] - u[:, 1:]
    F0 = chain.precompression_N
    if model.contact == "hertz":
        x = du / chain.delta
        xc = np.maximum(x, -1.0)
        with np.errstate(divide="ignore"):
            G = 0.4 * np.expm1(2.5 * np.log1p(xc)) - xc
        p = F0 * chain.delta * np.where(x < -1.0, G - (x - xc), G)
        xa = (u0 - u[:, 0]) / chain.delta_actuator
        xe = u[:, -1] / chain.delta_wall
        ea = F0 * chain.delta_actuator * np.where(xa >= -1.0, 0.5 * xa**2, -0.5 - xa)
        ee = F0 * chain.delta_wall * np.where(xe >= -1.0, 0.5 * xe**2, -0.5 - xe)
    else:
        p = 0.5 * chain.k * du**2
        ea = 0.5 * chain.k_actuator * (u0 - u[:, 0]) ** 2
        ee = 0.5 * chain.k_wall * u[:, -1] ** 2
    e[:, :-1] += 0.5 * p
    e[:, 1:] += 0.5 * p
    e[:, 0] += ea
    e[:, -1] += ee
    return e


def rel_velocity_error(v: NDArray[np.float64], v_ref: NDArray[np.float64]) -> float:
    """max |v - v_ref| / max |v_ref| over all samples and particles (the issue's error measure)."""
    v = np.asarray(v)
    v_ref = np.asarray(v_ref)
    if v.shape != v_ref.shape:
        raise ValueError(f"velocity arrays differ in shape: {v.shape} vs reference {v_ref.shape}")
    scale = float(np.max(np.abs(v_ref)))
    if not scale > 0:
        raise ValueError("reference velocity is identically zero; relative error undefined")
    return float(np.max(np.abs(v - v_ref)) / scale)
