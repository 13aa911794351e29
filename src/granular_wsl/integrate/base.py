"""What every integration method shares: the settings (:class:`Solver`), the result
(:class:`Simulation`), the error (:class:`SimulationError`), the sampling grid and the absolute
tolerances relative to the drive scale."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation
from ..physics.motion import velocity_scale
from .methods import FIXED_STEP_METHODS


class SimulationError(RuntimeError):
    """The integrator failed or produced non-finite values; no output is written."""


@dataclass(frozen=True)
class Solver:
    """Integrator settings. ``rtol`` is relative; ``atol`` is relative to the drive scale:
    the absolute tolerance is atol*A on displacements and atol*A*omega_max on velocities, with A
    the actuator amplitude and omega_max the highest linear eigenfrequency (rad/s)."""

    method: str = "DOP853"
    rtol: float = 1e-8
    atol: float = 1e-8
    dt_sample_s: float = 1e-6
    max_step_s: float = math.inf
    fixed_step_s: float | None = None  # step of the symplectic methods (rtol/atol unused there)

    def __post_init__(self) -> None:
        for n in ("rtol", "atol", "dt_sample_s"):
            v = getattr(self, n)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"solver.{n} must be positive and finite, got {v!r}")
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
                   dt_sample_s=float(s["dt_sample_s"]), fixed_step_s=None if fixed is None else float(fixed))


@dataclass
class Simulation:
    """A solved trajectory sampled on the uniform grid t (s)."""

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



def sample_grid(duration_s: float, dt_sample_s: float) -> tuple[int, NDArray[np.float64]]:
    """(n_t, t): the uniform sampling grid 0, dt, ..., duration (s) every method writes onto."""
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
    n_t = int(round(duration_s / dt_sample_s)) + 1
    return n_t, np.arange(n_t) * dt_sample_s


def atol_vector(chain: Chain, exc: Excitation, solver: Solver,
                scale: tuple[float, float] | None = None) -> NDArray[np.float64]:
    """Absolute tolerances of every adaptive method: atol*A (u) and atol*A*omega_max (v).

    ``scale`` = (A, omega_max) from ``physics.motion.velocity_scale`` if already computed."""
    n = chain.n_particles
    A, omega_max = velocity_scale(chain, exc) if scale is None else scale
    return np.concatenate((np.full(n, solver.atol * A), np.full(n, solver.atol * A * omega_max)))

