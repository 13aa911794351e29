"""Nonlinear equations of motion, paper Eq. (4) with the boundary equations (6a)/(6b).

    m u_j'' = F_{j-1} - F_j - (m/tau) u_j',
    F_j = beta_j [delta_j + u_j - u_{j+1}]_+^{3/2}        (Hertz contact j, 1 <= j <= N-1)
    F_0 = k_a [delta_a + u_0(t) - u_1]_+,  F_N = k_e [delta_e + u_N]_+   (linear end springs)

Static equilibrium makes every F_j equal F0 at rest, so we integrate the *dynamic* forces
f_j = F_j - F0 = F0 g(x_j) with x_j = (u_j - u_{j+1}) / delta_j and

    g(x) = (1 + x)_+^{3/2} - 1 = expm1(1.5 log1p(max(x, -1)))

which never subtracts two numbers of size F0 (the dynamic force is ~1e-2 F0) and keeps the
clamp [.]_+ exact: g = -1 exactly when the contact opens (x <= -1). NaN propagates as NaN:
``np.maximum`` keeps NaN, so a NaN is never mistaken for an open contact.

``contact="linear"`` replaces every contact by its tangent spring (Eq. 5, no clamp), the
linearised model of Sec. III A; ``damping_tau_s=None`` drops the damping term.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np
from numpy.typing import NDArray
from scipy import integrate

from .chain import Chain
from .excitation import Excitation, actuator_displacement

ContactModel = Literal["hertz", "linear"]
SCIPY_METHODS: tuple[str, ...] = ("RK45", "DOP853", "LSODA", "Radau", "BDF", "RK23")


class SimulationError(RuntimeError):
    """The integrator failed or produced non-finite values; no output is written."""


@dataclass(frozen=True)
class Model:
    """Which parts of Eq. (4) are kept."""

    contact: ContactModel = "hertz"
    damping_tau_s: float | None = 12.5e-3  # None: undamped

    def __post_init__(self) -> None:
        if self.contact not in ("hertz", "linear"):
            raise ValueError(f"model.contact must be 'hertz' or 'linear', got {self.contact!r}")
        if self.damping_tau_s is not None and not (self.damping_tau_s > 0 and math.isfinite(self.damping_tau_s)):
            raise ValueError(f"damping_tau_s must be positive (or damping off), got {self.damping_tau_s!r}")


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

    def __post_init__(self) -> None:
        for n in ("rtol", "atol", "dt_sample_s"):
            v = getattr(self, n)
            if not (v > 0 and math.isfinite(v)):
                raise ValueError(f"solver.{n} must be positive and finite, got {v!r}")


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


def hertz_dynamic_force(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """g(x) = (1 + x)_+^{3/2} - 1 (dimensionless), exact at the clamp, NaN-preserving."""
    with np.errstate(divide="ignore"):
        return np.expm1(1.5 * np.log1p(np.maximum(x, -1.0)))


def make_rhs(chain: Chain, exc: Excitation, model: Model) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    """First-order right-hand side y' = f(t, y), y = [u_1..u_N, v_1..v_N] (SI)."""
    n = chain.n_particles
    m = chain.mass
    F0 = chain.precompression_N
    delta = chain.delta
    k_lin = chain.k
    inv_delta = 1.0 / delta
    da, de = chain.delta_actuator, chain.delta_wall
    ka, ke = chain.k_actuator, chain.k_wall
    damp = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    hertz = model.contact == "hertz"

    def rhs(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        u = y[:n]
        v = y[n:]
        du = u[:-1] - u[1:]
        u0 = float(actuator_displacement(exc, t))
        if hertz:
            f = F0 * hertz_dynamic_force(du * inv_delta)
            fa = F0 * np.maximum((u0 - u[0]) / da, -1.0)
            fe = F0 * np.maximum(u[-1] / de, -1.0)
        else:
            f = k_lin * du
            fa = ka * (u0 - u[0])
            fe = ke * u[-1]
        force = np.empty(n)
        force[0] = fa
        force[1:] = f
        force[:-1] -= f
        force[-1] -= fe
        return np.concatenate((v, force / m - damp * v))

    return rhs


def wall_force(chain: Chain, u_last: NDArray[np.float64], model: Model) -> NDArray[np.float64]:
    """Dynamic force transmitted to the wall sensor, k_e[delta_e + u_N]_+ - F0, in N."""
    if model.contact == "linear":
        return chain.k_wall * u_last
    return chain.precompression_N * np.maximum(u_last / chain.delta_wall, -1.0)


def velocity_scale(chain: Chain, exc: Excitation) -> tuple[float, float]:
    """(A, omega_max): the drive amplitude and the highest linear eigenfrequency, rad/s."""
    from .linear import max_frequency_hz

    omega_max = 2 * np.pi * max_frequency_hz(chain)
    return abs(exc.amplitude_m), omega_max


def simulate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float) -> Simulation:
    """Integrate Eq. (4) from rest over [0, duration_s] and sample every ``dt_sample_s``.

    Methods: SciPy's ``RK45``, ``DOP853``, ``LSODA``, ``Radau``, ``BDF``, ``RK23`` (reference
    path, Python right-hand side, dense output onto the grid). Raises SimulationError if the
    solver fails or any state is non-finite.
    """
    if not (duration_s > 0 and math.isfinite(duration_s)):
        raise ValueError(f"duration_s must be positive and finite, got {duration_s!r}")
    if solver.method not in SCIPY_METHODS:
        from . import fast  # the compiled path registers further methods

        return fast.simulate(chain, exc, model, solver, duration_s)
    n = chain.n_particles
    n_t = int(round(duration_s / solver.dt_sample_s)) + 1
    t_grid = np.arange(n_t) * solver.dt_sample_s
    A, omega_max = velocity_scale(chain, exc)
    atol = np.concatenate((np.full(n, solver.atol * A), np.full(n, solver.atol * A * omega_max)))
    rhs = make_rhs(chain, exc, model)
    cls = integrate._ivp.ivp.METHODS[solver.method]  # type: ignore[attr-defined]
    y = np.zeros((n_t, 2 * n))
    start = time.perf_counter()
    ode = cls(rhs, 0.0, np.zeros(2 * n), t_grid[-1], rtol=solver.rtol, atol=atol,
              max_step=solver.max_step_s)
    n_steps = 0
    i = 1  # y[0] = 0: the chain starts at rest in static equilibrium
    while ode.status == "running":
        msg = ode.step()
        if ode.status == "failed":
            raise SimulationError(f"{solver.method} failed at t = {ode.t:.6g} s: {msg}")
        n_steps += 1
        if not np.all(np.isfinite(ode.y)):
            raise SimulationError(f"{solver.method}: non-finite state at t = {ode.t:.6g} s "
                                  f"(step {n_steps}); lower rtol/atol or use a stiff method")
        j = np.searchsorted(t_grid, ode.t, side="right")
        if j > i:
            y[i:j] = ode.dense_output()(t_grid[i:j]).T
            i = j
    wall = time.perf_counter() - start
    if i < n_t:
        raise SimulationError(f"{solver.method} stopped at t = {ode.t:.6g} s before {t_grid[-1]:.6g} s")
    if not np.all(np.isfinite(y)):
        raise SimulationError(f"{solver.method}: non-finite sampled values")
    u, v = y[:, :n], y[:, n:]
    return Simulation(t=t_grid, u=u, v=v, u0=actuator_displacement(exc, t_grid),
                      f_wall=wall_force(chain, u[:, -1], model), solver=f"scipy.{solver.method}",
                      rtol=solver.rtol, atol=solver.atol, n_steps=n_steps,
                      n_rhs=int(ode.nfev), wall_time_s=wall)


def linear_wall_force_per_metre(chain: Chain, exc: Excitation, model: Model, duration_s: float,
                                dt_s: float = 1e-6) -> float:
    """max |F_wall| / A of the linearised, damped chain for this excitation shape (N/m).

    Used to set the drive amplitude from a target transmitted force (the paper's ~0.55 N,
    PAPER_NOTES 11). Exact linear response by scipy.signal.lsim on the state space of Eq. (5)
    with the damping term kept.
    """
    from scipy.signal import StateSpace, lsim

    from .excitation import with_amplitude
    from .linear import stiffness_matrix

    n = chain.n_particles
    K = stiffness_matrix(chain)
    damp = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    Amat = np.block([[np.zeros((n, n)), np.eye(n)], [-K / chain.mass, -damp * np.eye(n)]])
    B = np.zeros((2 * n, 1))
    B[n, 0] = chain.k_actuator / chain.mass
    C = np.zeros((1, 2 * n))
    C[0, n - 1] = chain.k_wall
    t = np.arange(int(round(duration_s / dt_s)) + 1) * dt_s
    u0 = actuator_displacement(with_amplitude(exc, 1.0), t)
    _, yout, _ = lsim(StateSpace(Amat, B, C, np.zeros((1, 1))), u0, t)
    return float(np.max(np.abs(yout)))
