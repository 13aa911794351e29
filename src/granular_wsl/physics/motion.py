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
from dataclasses import dataclass
from typing import Callable, Literal

import numpy as np
import scipy
from numpy.typing import NDArray

from .chain import Chain
from .excitation import Excitation, actuator_displacement, with_amplitude
from .linear import max_frequency_hz, stiffness_matrix

ContactModel = Literal["hertz", "linear"]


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


def tangent_stiffness(chain: Chain, u: NDArray[np.float64], u0: float, model: Model
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(diagonal, off-diagonal) of the tangent stiffness -d(force)/du of Eq. (4) at state u (N/m).

    Contact j contributes c_j = dF_j/d(u_j - u_{j+1}) = (3/2) beta_j [delta_j + u_j - u_{j+1}]_+^{1/2}
    = (3/2) (F0/delta_j) sqrt(1 + x_j) while closed and 0 once open (x_j <= -1); the end springs
    contribute k_a, k_e while closed. At rest c_j = k_j of Eq. (5); ``contact="linear"`` uses k_j.
    NaN stays NaN (``np.sqrt`` of NaN)."""
    if model.contact == "linear":
        c, ca, ce = chain.k, chain.k_actuator, chain.k_wall
    else:
        x = (u[:-1] - u[1:]) / chain.delta
        open_ = x <= -1.0
        c = np.where(open_, 0.0, 1.5 * chain.precompression_N / chain.delta * np.sqrt(np.where(open_, 0.0, 1.0 + x)))
        ca = chain.k_actuator if (u0 - u[0]) / chain.delta_actuator > -1.0 else 0.0
        ce = chain.k_wall if u[-1] / chain.delta_wall > -1.0 else 0.0
    diag = np.zeros(chain.n_particles)
    diag[:-1] += c
    diag[1:] += c
    diag[0] += ca
    diag[-1] += ce
    return diag, -c


def make_jacobian(chain: Chain, exc: Excitation, model: Model, sparse: bool = False
                  ) -> Callable[[float, NDArray[np.float64]], object]:
    """Analytic Jacobian d f / d y of ``make_rhs`` (2N x 2N): [[0, I], [-K_t(u)/m, -I/tau]] with
    K_t the tangent stiffness (``tangent_stiffness``). Dense, or CSC when ``sparse``."""
    n = chain.n_particles
    m = chain.mass
    damp = 0.0 if model.damping_tau_s is None else 1.0 / model.damping_tau_s
    eye = np.arange(n)

    def jac(t: float, y: NDArray[np.float64]):
        diag, off = tangent_stiffness(chain, y[:n], float(actuator_displacement(exc, t)), model)
        if sparse:
            rows = np.r_[eye, n + eye, n + eye, n + eye[:-1], n + eye[1:]]
            cols = np.r_[n + eye, n + eye, eye, eye[1:], eye[:-1]]
            vals = np.r_[np.ones(n), np.full(n, -damp), -diag / m, -off / m, -off / m]
            return scipy.sparse.csc_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
        J = np.zeros((2 * n, 2 * n))
        J[eye, n + eye] = 1.0
        J[n + eye, n + eye] = -damp
        J[n + eye, eye] = -diag / m
        J[n + eye[:-1], eye[1:]] = -off / m
        J[n + eye[1:], eye[:-1]] = -off / m
        return J

    return jac


def wall_force(chain: Chain, u_last: NDArray[np.float64], model: Model) -> NDArray[np.float64]:
    """Dynamic force transmitted to the wall sensor, k_e[delta_e + u_N]_+ - F0, in N."""
    if model.contact == "linear":
        return chain.k_wall * u_last
    return chain.precompression_N * np.maximum(u_last / chain.delta_wall, -1.0)


def contact_forces(chain: Chain, u: NDArray[np.float64], model: Model) -> NDArray[np.float64]:
    """Dynamic force f_j = F_j - F0 in every Hertz contact j = 1..N-1 (between particles j and
    j+1), N, compression positive, at each sample of the displacements ``u`` (n_t, N) of all
    particles (Eq. 4): F0 g((u_j - u_{j+1}) / delta_j), -F0 where the contact is open (the total
    force F_j is then 0); ``contact="linear"``: k_j (u_j - u_{j+1}) (Eq. 5). Returns (n_t, N-1).
    The end springs' forces are ``wall_force`` (wall) and F0 max((u0 - u_1) / delta_a, -1)."""
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[None, :]
    if u.shape[-1] != chain.n_particles:
        raise ValueError(f"contact_forces: u has {u.shape[-1]} columns for a chain of {chain.n_particles} particles; "
                         "pass the displacements of every particle (a run saved with Save(particles=None))")
    du = u[:, :-1] - u[:, 1:]
    if model.contact == "linear":
        return chain.k * du
    return chain.precompression_N * hertz_dynamic_force(du / chain.delta)


def particle_positions(chain: Chain, radius_m: float, u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Centre of every particle along the chain, m, particle 1 at 0 at rest: the crossed
    cylinders of radius ``radius_m`` touch at centre spacing 2R - delta_j when precompressed
    (``static_spacing``), plus the displacements ``u`` (n_t, N). A pulse's speed in m/s is its
    arrival at two particles divided by their distance (not by their index difference)."""
    u = np.asarray(u, dtype=float)
    if u.shape[-1] != chain.n_particles:
        raise ValueError(f"particle_positions: u has {u.shape[-1]} columns for a chain of {chain.n_particles} particles")
    return np.r_[0.0, np.cumsum(static_spacing(chain, radius_m))] + u


def static_spacing(chain: Chain, radius_m: float) -> NDArray[np.float64]:
    """Centre-to-centre distance of neighbours at rest, 2R - delta_j (m), j = 1..N-1."""
    if not (radius_m > 0 and math.isfinite(radius_m)):
        raise ValueError(f"radius_m must be positive and finite, got {radius_m!r} (material.radius, m)")
    return 2.0 * radius_m - chain.delta


def velocity_scale(chain: Chain, exc: Excitation) -> tuple[float, float]:
    """(A, omega_max): the displacement scale of the response (``Excitation.displacement_scale_m``:
    a drive's amplitude) and the highest linear eigenfrequency, rad/s."""
    omega_max = 2 * np.pi * max_frequency_hz(chain)
    return exc.displacement_scale_m(omega_max), omega_max


def initial_state(chain: Chain, exc: Excitation) -> NDArray[np.float64]:
    """y(0) = [u_1..u_N, v_1..v_N] of the run: every particle at rest at its static position but
    particle 1, which starts with ``exc.initial_velocity_m_per_s`` (0 for the actuator drives)."""
    y0 = np.zeros(2 * chain.n_particles)
    y0[chain.n_particles] = exc.initial_velocity_m_per_s
    return y0


#: a drive is weakly nonlinear (the regime of the paper's chirps and pulses) while its displacement
#: amplitude stays below this fraction of the smallest static overlap of the chain (Hertz contacts and
#: the actuator spring, which the actuator compresses directly): the paper's 3.8 nm drive is 1.8e-3 of
#: its 2.1 um; a contact opens where a relative displacement reaches its overlap (ratio 1).
WEAK_DRIVE_OVERLAP_FRACTION = 0.1


def max_group_velocity(chain: Chain) -> float:
    """Upper bound on the group velocity of the linearised chain (Eq. 5), particles per second:
    sqrt(k_max / m), the long-wave speed of the uniform chain of the stiffest contact (its
    dispersion omega = 2 sqrt(k/m) sin(q/2) has d omega/dq <= sqrt(k/m)); a softer contact anywhere
    only slows the wave."""
    return math.sqrt(float(np.max(chain.k)) / chain.mass)


def drive_reference_time_s(exc: Excitation) -> float:
    """When the drive is at full strength (``Excitation.reference_time_s``): the end of the chirp's
    taper, the GMSP's envelope peak, else 0 (the earliest time, so that the arrival bound stays a
    lower bound), s."""
    return float(exc.reference_time_s)


def wave_arrival_time_s(chain: Chain, exc: Excitation) -> float:
    """Earliest time the drive at full strength can reach the wall: its reference time
    (:func:`drive_reference_time_s`) plus (N - 1) / :func:`max_group_velocity`, s. A record
    shorter than this holds (almost) no force at the wall, whatever the amplitude (paper chain,
    chirp: 0.2 ms taper + 0.24 ms)."""
    return drive_reference_time_s(exc) + (chain.n_particles - 1) / max_group_velocity(chain)


def smallest_static_overlap(chain: Chain) -> float:
    """min(delta_a, delta_j): the smallest static overlap of the actuator spring and the Hertz
    contacts, m (the wall spring is driven only through the chain)."""
    return float(min(chain.delta_actuator, np.min(chain.delta)))


def check_reachable(chain: Chain, exc: Excitation, duration_s: float, key: str = "max_force_N") -> None:
    """Raise ValueError unless a wave driven by ``exc`` reaches the wall within ``duration_s``
    (:func:`wave_arrival_time_s`): a target wall force is then reachable; otherwise its gain would
    be ~0 and the amplitude unbounded. ``key`` names the setting in the message."""
    t_arr = wave_arrival_time_s(chain, exc)
    if not duration_s >= t_arr:
        raise ValueError(
            f"{key}: a target force at the wall needs a record in which the drive reaches the wall, but the "
            f"record is {duration_s:.4g} s and the wave needs at least {t_arr:.4g} s ({drive_reference_time_s(exc):.3g} s "
            f"until the drive is at full strength, then {chain.n_particles - 1} contacts at <= "
            f"{max_group_velocity(chain):.4g} particles/s, chain {chain.name!r}); the linear gain would be ~0 and the "
            f"amplitude unbounded. Fix: a duration_s of at least {t_arr:.3g} s, or set the drive by displacement_m.")


def linear_wall_force_per_metre(chain: Chain, exc: Excitation, model: Model, duration_s: float,
                                dt_s: float = 1e-6) -> float:
    """max |F_wall| / A of the linearised, damped chain for this excitation shape (N/m).

    Used to set the drive amplitude from a target transmitted force (the paper's ~0.55 N,
    docs/paper_notes.md 11). Exact linear response by scipy.signal.lsim on the state space of Eq. (5)
    with the damping term kept. Refuses (ValueError, :func:`check_reachable`) a record too short
    for the wave to reach the wall.
    """
    check_reachable(chain, exc, duration_s)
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
    _, yout, _ = scipy.signal.lsim(scipy.signal.StateSpace(Amat, B, C, np.zeros((1, 1))), u0, t)
    return float(np.max(np.abs(yout)))



def contacts_open_fraction(chain: Chain, u: NDArray[np.float64]) -> float:
    """Fraction of (sample, contact) pairs with an open Hertz contact, x_j <= -1 (NaN excluded);
    ``u`` is the (n_t, N) displacement record."""
    x = (u[:, :-1] - u[:, 1:]) / chain.delta
    return float(np.mean(x <= -1.0))
