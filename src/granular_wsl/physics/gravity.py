"""Gravity in the vertical chain: the claim audit of paper Sec. II (text after Eq. 4).

The paper neglects gravity, "because the additional static compression at the bottom of the
chain is about 2 % of the applied precompression, which leads to only 1.1 % variation in band
edge frequencies" (docs/paper_notes.md 12). This module recomputes both numbers.

Geometry (paper Fig. 1a, docs/paper_notes.md 7): the chain stands vertically, the actuator at the
bottom, the static force sensor at the upper bracket, and particles count from the actuator:
particle 1 is the lowest. The sensor at the top measures F0, so the topmost spring (wall,
k_e) carries F0, and contact j (between particles j and j+1) also carries the weight of the
N - j particles above it:

    F_j = F0 + (N - j) m g,   j = 1..N-1;     F_a = F0 + N m g (actuator spring);   F_e = F0.

Each Hertz contact then sits at its own static point (Eq. 1):

    delta_j = (F_j / beta_j)^(2/3),   k_j = 3/2 beta_j^(2/3) F_j^(1/3)   (docs/paper_notes.md 1),

so k_j grows as F_j^(1/3) and every band edge of Eq. (6), sqrt(2 k/m), as F_j^(1/6). The
boundary springs are linear: their stiffness does not change, only their overlap
delta_a = F_a / k_a. Gravity is a constant force, balanced by this static state, so the
linearised dynamics about it (Eq. 5) only see the new k_j.

Only the linear analysis is provided (band edges, eigenmodes). ``dynamics.simulate`` assumes
one F0 for all contacts; a gravity-loaded nonlinear simulation is not implemented.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.constants import g as STANDARD_GRAVITY

from .chain import Chain, local_band_edges
from .contact import linear_stiffness, static_overlap
from .linear import Eigenmodes, eigenmodes

__all__ = ["STANDARD_GRAVITY", "GravityState", "static_forces", "gravity_state",
           "stiffness_equivalent_chain", "loaded_chain", "gravity_audit"]


@dataclass(frozen=True)
class GravityState:
    """Static state of the vertical chain under gravity (SI)."""

    force_contacts_N: NDArray[np.float64]  # F_j, (N-1,)
    force_actuator_N: float  # F_a, bottom linear spring
    force_wall_N: float  # F_e = F0, measured at the top
    delta_m: NDArray[np.float64]  # delta_j, (N-1,)
    k_N_per_m: NDArray[np.float64]  # k_j, (N-1,)
    delta_actuator_m: float
    delta_wall_m: float


def _check_g(g: float) -> float:
    if not (math.isfinite(g) and g >= 0):
        raise ValueError(f"claims.gravity_m_per_s2 must be a finite number >= 0 (9.80665 on Earth), got {g!r}")
    return float(g)


def static_forces(chain: Chain, g: float = STANDARD_GRAVITY) -> tuple[float, NDArray[np.float64], float]:
    """(F_a, F_j for j = 1..N-1, F_e) in N: F_j = F0 + (N - j) m g, F_a = F0 + N m g, F_e = F0."""
    g = _check_g(g)
    n = chain.n_particles
    j = np.arange(1, n, dtype=float)
    w = chain.mass * g
    F0 = chain.precompression_N
    return F0 + n * w, F0 + (n - j) * w, F0


def gravity_state(chain: Chain, g: float = STANDARD_GRAVITY) -> GravityState:
    """Overlaps and linearised stiffnesses of every contact at its own static force F_j."""
    Fa, Fj, Fe = static_forces(chain, g)
    delta = np.array([static_overlap(b, F) for b, F in zip(chain.beta, Fj)], dtype=float)
    k = np.array([linear_stiffness(b, F) for b, F in zip(chain.beta, Fj)], dtype=float)
    return GravityState(force_contacts_N=Fj, force_actuator_N=float(Fa), force_wall_N=float(Fe),
                        delta_m=delta, k_N_per_m=k, delta_actuator_m=float(Fa / chain.k_actuator),
                        delta_wall_m=float(Fe / chain.k_wall))


def stiffness_equivalent_chain(chain: Chain, k_N_per_m: NDArray[np.float64], name: str | None = None) -> Chain:
    """A chain whose linearised stiffnesses ``.k`` equal ``k_N_per_m`` at the chain's F0.

    ``linear.eigenmodes`` and ``chain.local_band_edges`` read a chain only through ``.k``,
    ``.mass``, ``k_actuator``, ``k_wall``; inverting k = 3/2 beta^(2/3) F0^(1/3) gives the
    beta' = (k / (3/2 F0^(1/3)))^(3/2) that reproduces any stiffness profile. For linear
    analysis only: ``.delta`` of the result is *not* the physical overlap.
    """
    k = np.asarray(k_N_per_m, dtype=float)
    if k.shape != chain.beta.shape or not np.all(np.isfinite(k) & (k > 0)):
        raise ValueError(f"stiffness profile must hold {chain.beta.size} positive finite values "
                         f"(one per contact of chain {chain.name!r}), got {k_N_per_m!r}")
    beta = (k / (1.5 * chain.precompression_N ** (1.0 / 3.0))) ** 1.5
    return chain.with_(beta=beta, name=name or chain.name)


def loaded_chain(chain: Chain, g: float = STANDARD_GRAVITY) -> Chain:
    """The linearised gravity-loaded chain (see :func:`stiffness_equivalent_chain`)."""
    return stiffness_equivalent_chain(chain, gravity_state(chain, g).k_N_per_m, name=f"{chain.name}+gravity")


def gravity_audit(chain: Chain, g: float = STANDARD_GRAVITY) -> dict[str, float]:
    """Numbers that test the paper's gravity claim, all as fractions (0.01 = 1 %).

    * ``extra_force_bottom_contact``: (F_1 - F0)/F0, lowest Hertz contact (N-1 particles above);
    * ``extra_force_actuator``: (F_a - F0)/F0, the spring on the actuator (all N particles);
    * ``band_edge_change_max``: largest |f/f0 - 1| over f_a, f_b, f_c of every cell (Eq. 6);
    * ``band_edge_change_bottom_cell``: the same for the lowest unit cell (contacts 1, 2);
    * ``band_edge_scaling_prediction``: (F_1/F0)^(1/6) - 1, the F^(1/6) law at the bottom;
    * ``eigenfreq_change_max``: largest |f/f0 - 1| over the eigenfrequencies of Eq. (5);
    * ``k_change_max``: largest k_j/k_j(F0) - 1.
    """
    state = gravity_state(chain, g)
    loaded = loaded_chain(chain, g)
    be0, be1 = local_band_edges(chain), local_band_edges(loaded)
    edges = ("f_a_hz", "f_b_hz", "f_c_hz")
    rel = np.concatenate([be1[e] / be0[e] - 1.0 for e in edges])
    bottom = np.array([be1[e][0] / be0[e][0] - 1.0 for e in edges])
    f0: Eigenmodes = eigenmodes(chain)
    f1 = eigenmodes(loaded)
    F0 = chain.precompression_N
    return {
        "weight_per_particle_N": chain.mass * _check_g(g),
        "extra_force_bottom_contact": float(state.force_contacts_N[0] / F0 - 1.0),
        "extra_force_actuator": float(state.force_actuator_N / F0 - 1.0),
        "band_edge_change_max": float(np.max(np.abs(rel))),
        "band_edge_change_bottom_cell": float(np.max(np.abs(bottom))),
        "band_edge_scaling_prediction": float((state.force_contacts_N[0] / F0) ** (1.0 / 6.0) - 1.0),
        "eigenfreq_change_max": float(np.max(np.abs(f1.freq_hz / f0.freq_hz - 1.0))),
        "k_change_max": float(np.max(state.k_N_per_m / chain.k - 1.0)),
    }
