"""Linearised chain, paper Eq. (5) with the boundary springs of Eqs. (6a)/(6b).

M u'' = -K u with K tridiagonal: contact j adds k_j between particles j and j+1, the actuator
spring k_a sits on particle 1 and the wall spring k_e on particle N (the actuator held still).
Also the Bloch dispersion of an infinite dimer (Fig. 2a), and the eigenmodes of many chains of one
length at once (``ChainStack``, ``stacked_eigenmodes``: one LAPACK call for the stack, the bits of
``eigenmodes`` chain by chain).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy
from numpy.typing import NDArray

from .chain import Chain


def stiffness_matrix(chain: Chain) -> NDArray[np.float64]:
    """Dense stiffness matrix K (N x N, N/m) of Eq. (5) with k_a and k_e on the diagonal ends."""
    diag, off = tridiagonal_stiffness(chain)
    return np.diag(diag) + np.diag(off, 1) + np.diag(off, -1)


def tridiagonal_stiffness(chain: Chain) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(diagonal, off-diagonal) of the stiffness matrix K of Eq. (5), N/m (k_a, k_e at the ends)."""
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
    diag, off = tridiagonal_stiffness(chain)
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


@dataclass(frozen=True)
class ChainStack:
    """M linearised chains of N particles that share the mass and the end springs (Eq. 5): the
    contact stiffnesses k (M, N-1), N/m, one chain per row. What ``stacked_eigenmodes`` needs of
    a ``Chain``, for many chains without one object each."""

    k: NDArray[np.float64]  # (M, N-1)
    mass: float
    k_actuator: float
    k_wall: float

    def __post_init__(self) -> None:
        k = np.asarray(self.k, dtype=float)
        if k.ndim != 2 or k.shape[1] < 1:
            raise ValueError(f"ChainStack.k must be (chains, contacts), got shape {k.shape}")
        bad = np.argwhere(~(np.isfinite(k) & (k > 0)))
        if bad.size:
            i, j = (int(x) for x in bad[0])
            raise ValueError(f"ChainStack: stiffness of contact {j + 1} of chain {i} is {float(k[i, j])!r}; every "
                             "contact stiffness must be finite and > 0")
        object.__setattr__(self, "k", k)

    @classmethod
    def of(cls, chains: Sequence[Chain]) -> "ChainStack":
        """The stack of ``chains`` (equal length, mass and end springs), k from ``Chain.k``."""
        first = chains[0]
        for c in chains[1:]:
            if (c.n_particles, c.mass, c.k_actuator, c.k_wall) != (first.n_particles, first.mass, first.k_actuator,
                                                                   first.k_wall):
                raise ValueError(f"ChainStack.of: chain {c.name!r} differs from {first.name!r} in length, mass or "
                                 "end springs; a stack holds chains that share them")
        return cls(np.array([c.k for c in chains]), first.mass, first.k_actuator, first.k_wall)

    @property
    def n_chains(self) -> int:
        return int(self.k.shape[0])

    @property
    def n_particles(self) -> int:
        return int(self.k.shape[1]) + 1


@dataclass(frozen=True)
class StackedModes:
    """``Eigenmodes`` of every chain of a ``ChainStack``, stacked along the first axis."""

    freq_hz: NDArray[np.float64]  # (M, N)
    shapes: NDArray[np.float64]  # (M, N particles, N modes), each chain's (N, N) column-major as in Eigenmodes
    freq_uncertainty_hz: NDArray[np.float64]  # (M, N)

    def __getitem__(self, i: int) -> Eigenmodes:
        return Eigenmodes(freq_hz=self.freq_hz[i], shapes=self.shapes[i], freq_uncertainty_hz=self.freq_uncertainty_hz[i])


def stacked_eigenmodes(stack: ChainStack) -> StackedModes:
    """``eigenmodes`` of every chain of ``stack`` in one ``numpy.linalg.eigh`` call on the stacked
    dense K (M, N, N) of Eq. (5).

    LAPACK's dsyevd reduces a matrix to tridiagonal form with Householder reflectors; K already
    is tridiagonal, so every reflector is the identity (tau = 0) and it then runs the same dstedc
    on the same tridiagonal as ``eigenmodes``' dstevd: the same bits, chain by chain (tested)."""
    n = stack.n_particles
    diag = np.zeros((stack.n_chains, n))
    diag[:, :-1] += stack.k
    diag[:, 1:] += stack.k
    diag[:, 0] += stack.k_actuator
    diag[:, -1] += stack.k_wall
    K = np.zeros((stack.n_chains, n, n))
    i = np.arange(n)
    K[:, i, i] = diag
    K[:, i[1:], i[:-1]] = -stack.k
    K[:, i[:-1], i[1:]] = -stack.k
    lam, vec = np.linalg.eigh(K)
    bad = np.flatnonzero(np.any(lam <= 0, axis=1))
    if bad.size:
        raise ValueError(f"chain {int(bad[0])} of the stack: non-positive stiffness eigenvalue {lam[bad[0]].min():g}; "
                         "the linearised chain is not stable (check k_a, k_e and the angles)")
    big = np.argmax(np.abs(vec), axis=1)  # (M, modes): the particle of each mode's largest entry
    sign = np.sign(np.take_along_axis(vec, big[:, None, :], axis=1))
    # each chain's shapes column-major, as LAPACK returns them to eigenmodes: sums over the
    # particles then add in the same order (numpy sums a contiguous run pairwise)
    vec = np.swapaxes(np.ascontiguousarray(np.swapaxes(vec * sign, 1, 2)), 1, 2)
    freq = np.sqrt(lam / stack.mass) / (2 * np.pi)
    norm_k = np.abs(lam).max(axis=1, keepdims=True)
    dlam = np.finfo(float).eps * norm_k * n
    return StackedModes(freq_hz=freq, shapes=vec, freq_uncertainty_hz=dlam / (8 * np.pi**2 * stack.mass * freq))


def max_frequency_hz(chain: Chain) -> float:
    """The highest eigenfrequency of Eq. (5) alone (Hz): one eigenvalue of the tridiagonal K by
    bisection, O(N), instead of all modes and shapes (the tolerance scale of every simulation)."""
    diag, off = tridiagonal_stiffness(chain)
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
