"""A chain of N cylinders: contacts, static state and local band edges (paper Eq. 6).

Particles are numbered 1..N from the actuator side; contact j (1..N-1) joins particles j and
j+1 (docs/paper_notes.md 7). The actuator touches particle 1 through the linear spring k_a, the wall
(force sensor) touches particle N through k_e (Eqs. 6a/6b). Without gravity every contact
carries the same static force F0, so delta_j = (F0/beta_j)^(2/3), delta_a = F0/k_a,
delta_e = F0/k_e (docs/paper_notes.md 6).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .contact import (
    Eccentricity,
    check_angle,
    hertz_beta,
    linear_stiffness,
    static_overlap,
)
from .params import Boundary, Material


@dataclass(frozen=True)
class Chain:
    """Everything the equations of motion need about one chain, in SI units."""

    name: str
    angles_deg: NDArray[np.float64]  # (N-1,)
    beta: NDArray[np.float64]  # (N-1,) N/m^1.5
    mass: float  # kg, identical cylinders
    precompression_N: float  # F0
    k_actuator: float  # k_a, N/m
    k_wall: float  # k_e, N/m

    def __post_init__(self) -> None:
        beta = np.asarray(self.beta, float)
        bad = np.flatnonzero(~(np.isfinite(beta) & (beta > 0)))
        if bad.size:
            raise ValueError(
                f"chain {self.name!r}: beta of contact {bad[0] + 1} is {float(beta[bad[0]])!r}; every Hertz "
                "coefficient must be finite and > 0 (a NaN or invalid stiffness is an error, never an "
                "open contact). Fix the contact angle or the material.")
        if np.asarray(self.angles_deg).shape != beta.shape:
            raise ValueError(f"chain {self.name!r}: {np.size(self.angles_deg)} angles but {beta.size} beta values")
        for name in ("mass", "precompression_N", "k_actuator", "k_wall"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"chain {self.name!r}: {name} must be finite and > 0, got {v!r}")
        overlaps = np.r_[self.delta, self.delta_actuator, self.delta_wall]
        if not np.all(overlaps >= np.finfo(float).tiny):  # 1/delta of Eq. (4) must be finite
            raise ValueError(f"chain {self.name!r}: precompression_N = {self.precompression_N!r} N gives a static "
                             f"overlap of {overlaps.min():.3g} m, below the smallest normal float. Fix: a physical "
                             "precompression_N (the paper's: 100 N)")

    @property
    def n_particles(self) -> int:
        return int(self.beta.size) + 1

    @property
    def delta(self) -> NDArray[np.float64]:
        """Static overlaps delta_j of the Hertz contacts, m."""
        return static_overlap(self.beta, self.precompression_N)

    @property
    def k(self) -> NDArray[np.float64]:
        """Linearised contact stiffnesses k_j, N/m."""
        return linear_stiffness(self.beta, self.precompression_N)

    @property
    def delta_actuator(self) -> float:
        return self.precompression_N / self.k_actuator

    @property
    def delta_wall(self) -> float:
        return self.precompression_N / self.k_wall

    def with_(self, **changes: object) -> "Chain":
        """A copy with some fields replaced (e.g. another F0 or boundary)."""
        fields = {f: getattr(self, f) for f in self.__dataclass_fields__}
        fields.update(changes)
        return Chain(**fields)  # type: ignore[arg-type]


def build_chain(name: str, angles_deg: Sequence[float], material: Material,
                precompression_N: float, boundary: Boundary,
                eccentricity: Eccentricity = "approx") -> Chain:
    """Chain from its N-1 contact angles (degrees), via beta(alpha) of Eq. (2)."""
    angles = np.asarray(angles_deg, dtype=float)
    if angles.ndim != 1 or angles.size < 1:
        raise ValueError(f"chains.{name}.angles_deg must be a non-empty list of angles, got {angles_deg!r}")
    for j, a in enumerate(angles, start=1):
        check_angle(a, key=f"chains.{name}.angles_deg[{j - 1}] (contact {j})")
    if not (math.isfinite(precompression_N) and precompression_N > 0):
        raise ValueError(f"precompression_N must be positive and finite, got {precompression_N!r}")
    beta = np.array([hertz_beta(a, material, eccentricity) for a in angles])
    return Chain(name=name, angles_deg=angles, beta=beta, mass=material.mass,
                 precompression_N=float(precompression_N), k_actuator=boundary.k_actuator,
                 k_wall=boundary.k_wall)


@dataclass(frozen=True)
class ChainFactory:
    """What turns contact angles into a chain besides the angles: the material, the static
    precompression F0 (N), the boundary springs and the eccentricity model of Eq. (2). The one
    bundle the studies pass around (``.chain(angles)`` is :func:`build_chain`)."""

    material: Material
    precompression_N: float
    boundary: Boundary
    eccentricity: Eccentricity = "approx"

    def chain(self, angles_deg: Sequence[float], name: str = "chain") -> Chain:
        """The chain of these N-1 contact angles (degrees)."""
        return build_chain(name, angles_deg, self.material, self.precompression_N, self.boundary, self.eccentricity)


def chain_from_table(name: str, angles_deg: Sequence[float], beta: Sequence[float], mass: float,
                     precompression_N: float, boundary: Boundary) -> Chain:
    """Chain from a stored table (``results/chains/<chain>.csv``), F0 and boundary as given."""
    return Chain(name=name, angles_deg=np.asarray(angles_deg, float), beta=np.asarray(beta, float),
                 mass=float(mass), precompression_N=float(precompression_N),
                 k_actuator=boundary.k_actuator, k_wall=boundary.k_wall)


def chain_table(chain: Chain, eccentricity: str) -> dict[str, object]:
    """Columns of ``results/chains/<chain>.csv``: one row per contact (1-based, from the actuator)."""
    n = chain.n_particles
    return {
        "contact": np.arange(1, n),
        "particle_left": np.arange(1, n),
        "particle_right": np.arange(2, n + 1),
        "angle_deg": chain.angles_deg,
        "beta": chain.beta,
        "delta_m": chain.delta,
        "k_N_per_m": chain.k,
        "eccentricity_model": eccentricity,
        "mass_kg": chain.mass,
        "precompression_N": chain.precompression_N,
    }


def dimer_band_edges(k_soft: NDArray[np.float64] | float, k_hard: NDArray[np.float64] | float,
                     mass: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Band-edge angular frequencies (omega_a, omega_b, omega_c) of a dimer, paper Eq. (6), rad/s.

    omega_a = sqrt(2 k_s/m) tops the acoustic band, omega_b = sqrt(2 k_h/m) and
    omega_c = sqrt(2 (k_s + k_h)/m) bound the optical band, for k_s <= k_h.
    """
    ks = np.asarray(k_soft, float)
    kh = np.asarray(k_hard, float)
    if np.any(ks > kh):
        raise ValueError("dimer_band_edges needs k_soft <= k_hard (Eq. 6); swap the arguments")
    return np.sqrt(2 * ks / mass), np.sqrt(2 * kh / mass), np.sqrt(2 * (ks + kh) / mass)


def local_band_edges(chain: Chain) -> dict[str, NDArray[np.float64]]:
    """Local band edges along the chain (paper Sec. III A, Fig. 2b), in Hz.

    Each pair of adjacent contacts (j, j+1) is read as one dimer unit cell centred on particle
    j+1, with k_s = min and k_h = max of the two stiffnesses; Eq. (6) gives its band edges.
    Pairs (1,2), (3,4), ... are the chain's disjoint unit cells (``is_unit_cell``); the others
    interpolate between them.
    """
    k = chain.k
    if k.size < 2:
        raise ValueError(f"chain {chain.name!r} has one contact: no dimer cell for Eq. (6)")
    k1, k2 = k[:-1], k[1:]
    ks, kh = np.minimum(k1, k2), np.maximum(k1, k2)
    wa, wb, wc = dimer_band_edges(ks, kh, chain.mass)
    first = np.arange(1, k.size, dtype=float)  # first contact of the pair (1-based)
    return {
        "cell_first_contact": first,
        "center_particle": first + 1.0,
        "is_unit_cell": (first % 2 == 1).astype(float),
        "k_soft_N_per_m": ks,
        "k_hard_N_per_m": kh,
        "f_a_hz": wa / (2 * np.pi),
        "f_b_hz": wb / (2 * np.pi),
        "f_c_hz": wc / (2 * np.pi),
    }
