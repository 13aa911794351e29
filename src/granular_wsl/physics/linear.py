"""Linearised chain, paper Eq. (5) with the boundary springs of Eqs. (6a)/(6b).

M u'' = -K u with K tridiagonal: contact j adds k_j between particles j and j+1, the actuator
spring k_a sits on particle 1 and the wall spring k_e on particle N (the actuator held still).
Also the Bloch dispersion of an infinite dimer (Fig. 2a).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray

from .chain import Chain


def stiffness_matrix(chain: Chain) -> NDArray[np.float64]:
    """Dense stiffness matrix K (N x N, N/m) of Eq. (5) with k_a and k_e on the diagonal ends."""
    diag, off = _tridiagonal(chain)
    return np.diag(diag) + np.diag(off, 1) + np.diag(off, -1)


def _tridiagonal(chain: Chain) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    k = chain.k
    diag = np.zeros(chain.n_particles)
    diag[:-1] += k
    diag[1:] += k
    diag[0] += chain.k_actuator
    diag[-1] += chain.k_wall
    return diag, -k


@dataclass(frozen=True)
class Eigenmodes:
    """Normal modes of the linearised chain, ascending in frequency."""

    freq_hz: NDArray[np.float64]  # (N,)
    shapes: NDArray[np.float64]  # (N particles, N modes), unit 2-norm columns, largest entry > 0
    freq_uncertainty_hz: NDArray[np.float64]  # eigen-solver bound, see eigenmodes()

    @property
    def participation_number(self) -> NDArray[np.float64]:
        """(sum v^2)^2 / sum v^4 per mode: ~1 for a mode on one particle, ~2N/3 when extended."""
        p = self.shapes**2
        return p.sum(axis=0) ** 2 / (p**2).sum(axis=0)


def eigenmodes(chain: Chain) -> Eigenmodes:
    """Eigenfrequencies f = sqrt(lambda/m)/(2 pi) and mode shapes of Eq. (5).

    The symmetric tridiagonal solver is backward stable: |d lambda| <= c eps ||K||_2 with c of
    order one; we report eps ||K||_2 N / (8 pi^2 m f) (first-order d f = d lambda/(8 pi^2 m f))
    as the frequency uncertainty.
    """
    diag, off = _tridiagonal(chain)
    lam, vec = scipy.linalg.eigh_tridiagonal(diag, off)
    if np.any(lam <= 0):
        raise ValueError(f"chain {chain.name!r}: non-positive stiffness eigenvalue {lam.min():g}; "
                         "the linearised chain is not stable (check k_a, k_e and the angles)")
    sign = np.sign(vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])])
    vec = vec * sign
    freq = np.sqrt(lam / chain.mass) / (2 * np.pi)
    norm_k = np.abs(lam).max()
    dlam = np.finfo(float).eps * norm_k * chain.n_particles
    return Eigenmodes(freq_hz=freq, shapes=vec,
                      freq_uncertainty_hz=dlam / (8 * np.pi**2 * chain.mass * freq))


def max_frequency_hz(chain: Chain) -> float:
    """The highest eigenfrequency of Eq. (5) alone (Hz): one eigenvalue of the tridiagonal K by
    bisection, O(N), instead of all modes and shapes (the tolerance scale of every simulation)."""
    diag, off = _tridiagonal(chain)
    n = chain.n_particles
    lam = float(scipy.linalg.eigvalsh_tridiagonal(diag, off, select="i", select_range=(n - 1, n - 1))[0])
    if not lam > 0:
        raise ValueError(f"chain {chain.name!r}: non-positive stiffness eigenvalue {lam:g}; "
                         "the linearised chain is not stable (check k_a, k_e and the angles)")
    return float(np.sqrt(lam / chain.mass) / (2 * np.pi))


def dimer_dispersion(k_soft: float, k_hard: float, mass: float, n_q: int = 201
                     ) -> dict[str, NDArray[np.float64]]:
    """Bloch dispersion of an infinite dimer (Fig. 2a), unit cell length a = 1.

    omega^2 = (k_s + k_h)/m -+ sqrt((k_s + k_h)^2 - 4 k_s k_h sin^2(q a/2)) / m, q in [0, pi/a];
    acoustic (-) and optical (+) branches in Hz. Its edges are those of Eq. (6).
    """
    q = np.linspace(0.0, np.pi, n_q)
    s = k_soft + k_hard
    root = np.sqrt(s**2 - 4 * k_soft * k_hard * np.sin(q / 2) ** 2)
    return {
        "q": q,
        "acoustic_hz": np.sqrt(np.maximum(s - root, 0) / mass) / (2 * np.pi),
        "optical_hz": np.sqrt((s + root) / mass) / (2 * np.pi),
    }
