"""Analytic sensitivities of the linear-chain quantities to every contact angle and to
F0, E, nu, rho, k_a and k_e.

The quantities are those the pipeline reports from the linearised chain of Eq. (5): the WSL
frequencies and energy centres (labels WSL1, WSL2, ... as ``wsl_tracking.wsl_reference`` picks
them), the local band edges f_a, f_b, f_c of each disjoint dimer cell (Eq. 6) and the BO
period from the eigenmode spacing, T_B = 1/(f_hi - f_lo) of the dominant pair of excited
modes (``bloch.bo_from_modes``).

Method. Every parameter p enters through the tridiagonal stiffness matrix K of Eq. (5) and the
mass m (M = m I). With the unit eigenvectors phi_r of K, K phi_r = lambda_r phi_r:

* contact stiffness (text after Eq. 5): k_j = 3/2 beta_j^(2/3) F0^(1/3), so
  d ln k_j = 2/3 d ln beta_j + 1/3 d ln F0, with d ln beta/d E = 1/E and
  d ln beta/d nu = 2 nu/(1 - nu^2) from the prefactor 2E/(3(1 - nu^2)) of Eq. (2), and
  d beta/d alpha from Eq. (2) by the complex step (``dbeta_dalpha``);
* k_a and k_e sit on the first and last diagonal entries of K (Eqs. 6a/6b); rho enters through
  m = rho pi R^2 H only;
* eigenvalue perturbation: d lambda_r = phi_r^T dK phi_r; f_r = sqrt(lambda_r/m)/(2 pi), so
  d f_r = f_r/2 (d lambda_r/lambda_r - d m/m);
* eigenvector perturbation (Nelson's modal sum, exact for the full set of N modes of a
  symmetric matrix with distinct eigenvalues): d phi_r = sum_{s != r} phi_s
  (phi_s^T dK phi_r)/(lambda_r - lambda_s), so the energy centre c_r = sum_n n phi_r(n)^2
  (``wsl.localisation`` with unit shapes) changes by
  d c_r = 2 sum_{s != r} X_rs (phi_s^T dK phi_r)/(lambda_r - lambda_s), X_rs = sum_n n phi_r phi_s.
  M = m I, so the shapes, and the centres, do not depend on rho;
* band edges (Eq. 6): f_a = sqrt(2 k_s/m)/(2 pi), f_b = sqrt(2 k_h/m)/(2 pi),
  f_c = sqrt(2 (k_s + k_h)/m)/(2 pi) with k_s, k_h the smaller and larger stiffness of the
  cell (a cell whose two contacts are equally stiff has a kink there; the derivative given is
  that of the contact holding the min/max in ``chain.local_band_edges``);
* BO period: T_B = 1/(f_hi - f_lo), d T_B = -T_B^2 (d f_hi - d f_lo); the choice of the
  dominant pair is a discrete one and is held fixed (it jumps where two pairs tie).

d beta/d alpha. beta(alpha) of Eq. (2) is evaluated in complex arithmetic (SciPy's Carlson
integrals R_F, R_D accept complex arguments; K(m) = R_F(0, 1 - m, 1)) and differentiated by
the complex step, d beta/d alpha = Im beta(alpha + i h)/h with h = 1e-30 rad: no subtraction,
so the derivative carries the full double precision of beta itself. For the ``exact``
eccentricity model the root m(alpha) of Johnson's equation G(m) = B/A enters through the
implicit function theorem, dm/d alpha = (d(B/A)/d alpha)/G'(m), G' again by the complex step.
beta is stationary at 90 deg (the crossing angle folds, beta(90 + e) = beta(90 - e), and beta is
smooth there), so a 90 deg contact has zero first-order sensitivity.

Units. SI throughout; angle derivatives are per degree.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.contact import Eccentricity, check_angle, eccentricity_parameter
from ..physics.excitation import Excitation
from ..physics.linear import Eigenmodes, eigenmodes
from ..physics.params import Material
from .bloch import bo_from_modes
from .wsl import WSLCriteria
from .wsl_tracking import WSLReference

__all__ = ["PARAMETERS", "COLUMNS", "Direction", "beta_complex", "dbeta_dalpha", "directions",
           "eigen_derivatives", "band_edge_derivatives", "wsl_modes", "bo_pair", "sensitivity_table",
           "angle_gradients"]

#: parameter names of the sensitivity table, in its row order
PARAMETERS: tuple[str, ...] = ("angle_deg", "precompression_N", "youngs_modulus", "poisson_ratio",
                               "density", "k_actuator_N_per_m", "k_wall_N_per_m")
#: columns of ``results/tables/sensitivities_<chain>.csv``
COLUMNS: tuple[str, ...] = ("quantity", "parameter", "contact", "value", "derivative")

_H = 1e-30  # complex step, rad


def _beta_of(alpha_rad: complex, m: complex, material: Material) -> complex:
    """beta of Eq. (2) at angle alpha (rad) and eccentricity parameter m, complex-capable
    (the Carlson form of ``contact.hertz_beta``)."""
    brace = 4.0 / (3.0 * math.pi) * np.sqrt(scipy.special.elliprd(0.0, 1.0, 1.0 - m) * scipy.special.elliprd(0.0, 1.0 - m, 1.0))
    k_term = (2.0 / math.pi * scipy.special.elliprf(0.0, 1.0 - m, 1.0)) ** -1.5
    return complex(material.hertz_prefactor * np.sqrt(material.radius / np.sin(alpha_rad)) * k_term
                   * np.sqrt(brace))


def _m_approx(alpha_rad: complex) -> complex:
    """The paper's m = 1 - (B/A)^(-4/3) (``contact.eccentricity_parameter``), complex-capable."""
    c = np.cos(alpha_rad)
    return complex(-np.expm1(-(4.0 / 3.0) * (np.log1p(c) - np.log1p(-c))))


def beta_complex(alpha_deg: complex, material: Material) -> complex:
    """beta(alpha) of Eq. (2) with the paper's eccentricity approximation for a complex angle
    (deg); equals ``contact.hertz_beta(alpha, material, 'approx')`` for real alpha."""
    a = np.deg2rad(alpha_deg)
    return _beta_of(a, _m_approx(a), material)


def dbeta_dalpha(alpha_deg: float, material: Material, model: Eccentricity = "approx") -> float:
    """d beta / d alpha of Eq. (2) in N/m^1.5 per degree, by the complex step (module docstring)."""
    a_deg = check_angle(alpha_deg)
    a = math.radians(a_deg)
    if model == "approx":
        z = a + 1j * _H
        return float(np.imag(_beta_of(z, _m_approx(z), material)) / _H) * math.pi / 180.0
    if model == "exact":
        m = eccentricity_parameter(a_deg, "exact")
        c = math.cos(a)
        dratio = -2.0 * math.sin(a) / (1.0 - c) ** 2  # d/d alpha of B/A = (1 + c)/(1 - c)
        mz = m + 1j * _H
        dG = float(np.imag(scipy.special.elliprd(0.0, 1.0, 1.0 - mz) / scipy.special.elliprd(0.0, 1.0 - mz, 1.0)) / _H)
        dm = dratio / dG
        d = float(np.imag(_beta_of(a + 1j * _H, m + 1j * _H * dm, material)) / _H)
        return d * math.pi / 180.0
    raise ValueError(f"contact_law.eccentricity must be 'approx' or 'exact', got {model!r}")


@dataclass(frozen=True)
class Direction:
    """The derivative of the linear chain with respect to one parameter (per parameter unit):
    dK as its diagonal and off-diagonal, the contact stiffnesses dk_j, and d ln m."""

    parameter: str
    contact: int | None  # 1-based contact for angle_deg, else None
    d_diag: NDArray[np.float64]  # (N,) N/m per unit
    d_off: NDArray[np.float64]  # (N-1,)
    dk: NDArray[np.float64]  # (N-1,) contact stiffnesses
    dlog_mass: float


def _contact_direction(chain: Chain, name: str, contact: int | None, dk: NDArray[np.float64],
                       d_ka: float = 0.0, d_ke: float = 0.0, dlog_mass: float = 0.0) -> Direction:
    diag = np.zeros(chain.n_particles)
    diag[:-1] += dk
    diag[1:] += dk
    diag[0] += d_ka
    diag[-1] += d_ke
    return Direction(name, contact, diag, -dk, dk, dlog_mass)


def directions(chain: Chain, material: Material, model: Eccentricity = "approx") -> list[Direction]:
    """One ``Direction`` per contact angle (1..N-1), then F0, E, nu, rho, k_a, k_e (``PARAMETERS``).

    The chain's stiffnesses are its own (k = 3/2 beta^(2/3) F0^(1/3)); ``material`` supplies E,
    nu and rho and, with ``model``, d beta/d alpha of Eq. (2).
    """
    k = chain.k
    n = k.size
    out = []
    for j in range(n):
        dk = np.zeros(n)
        dk[j] = (2.0 / 3.0) * k[j] / chain.beta[j] * dbeta_dalpha(float(chain.angles_deg[j]), material, model)
        out.append(_contact_direction(chain, "angle_deg", j + 1, dk))
    nu = material.poisson_ratio
    out.append(_contact_direction(chain, "precompression_N", None, k / (3.0 * chain.precompression_N)))
    out.append(_contact_direction(chain, "youngs_modulus", None, (2.0 / 3.0) * k / material.youngs_modulus))
    out.append(_contact_direction(chain, "poisson_ratio", None, (2.0 / 3.0) * k * 2.0 * nu / (1.0 - nu**2)))
    out.append(_contact_direction(chain, "density", None, np.zeros(n), dlog_mass=1.0 / material.density))
    out.append(_contact_direction(chain, "k_actuator_N_per_m", None, np.zeros(n), d_ka=1.0))
    out.append(_contact_direction(chain, "k_wall_N_per_m", None, np.zeros(n), d_ke=1.0))
    return out


def _dk_modal(modes: Eigenmodes, d: Direction) -> NDArray[np.float64]:
    """phi_s^T dK phi_r for all modes (N x N)."""
    v = modes.shapes
    return v.T @ (d.d_diag[:, None] * v) + v[:-1].T @ (d.d_off[:, None] * v[1:]) \
        + v[1:].T @ (d.d_off[:, None] * v[:-1])


def eigen_derivatives(chain: Chain, modes: Eigenmodes, d: Direction
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(d f_r, d c_r) of every mode r for one parameter direction: eigenfrequency in Hz and
    energy centre sum_n n phi_r(n)^2 in particles, per parameter unit (module docstring)."""
    lam = chain.mass * (2 * np.pi * modes.freq_hz) ** 2  # eigenvalues of K
    B = _dk_modal(modes, d)
    dlam = np.diag(B)
    df = modes.freq_hz / 2.0 * (dlam / lam - d.dlog_mass)
    n = np.arange(1, chain.n_particles + 1)
    X = modes.shapes.T @ (n[:, None] * modes.shapes)
    gap = lam[:, None] - lam[None, :]  # lambda_r - lambda_s, rows r
    np.fill_diagonal(gap, np.inf)
    dc = 2.0 * np.sum(X * B / gap, axis=1)
    return df, dc


def band_edge_derivatives(chain: Chain, d: Direction) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """{'f_a' | 'f_b' | 'f_c': (value Hz, derivative Hz per unit)} of each disjoint unit cell
    (contacts 2c-1, 2c), Eq. (6) as in ``chain.local_band_edges``."""
    k = chain.k
    if k.size < 2:
        raise ValueError(f"chain {chain.name!r} has one contact: no dimer cell for Eq. (6)")
    k1, k2 = k[0:-1:2], k[1::2]
    dk1, dk2 = d.dk[0:-1:2], d.dk[1::2]
    first_soft = k1 <= k2
    ks, kh = np.where(first_soft, k1, k2), np.where(first_soft, k2, k1)
    dks, dkh = np.where(first_soft, dk1, dk2), np.where(first_soft, dk2, dk1)
    out = {}
    for name, kk, dkk in (("f_a", ks, dks), ("f_b", kh, dkh), ("f_c", ks + kh, dks + dkh)):
        f = np.sqrt(2.0 * kk / chain.mass) / (2 * np.pi)
        out[name] = (f, f / 2.0 * (dkk / kk - d.dlog_mass))
    return out


def wsl_modes(chain: Chain, modes: Eigenmodes, criteria: WSLCriteria = WSLCriteria()) -> dict[str, int]:
    """{label: mode index} of the chain's WSLs (``wsl_tracking.WSLReference.from_modes``);
    empty when no mode meets the criteria."""
    ref = WSLReference.from_modes(chain, modes, criteria)
    return {label: int(i) for label, i in zip(ref.labels, ref.mode_index)}


def bo_pair(chain: Chain, exc: Excitation, modes: Eigenmodes | None = None) -> tuple[int, int]:
    """(low, high) 0-based mode indices of the dominant BO pair of ``bloch.bo_from_modes``."""
    bo = bo_from_modes(chain, exc, modes)
    return bo.mode_low, bo.mode_high


def sensitivity_table(chain: Chain, material: Material, model: Eccentricity = "approx",
                      criteria: WSLCriteria = WSLCriteria(), bo_excitation: Excitation | None = None
                      ) -> pd.DataFrame:
    """Tidy table of ``COLUMNS``: one row per (quantity, parameter[, contact]).

    Quantities: ``WSL<n>_freq_hz`` and ``WSL<n>_centre_particle`` for the chain's WSLs
    (``wsl_modes``; none for a chain without localised modes in its optical band, such as
    the Fig. 5 designs), ``f_a_cell<c>_hz``, ``f_b_cell<c>_hz``, ``f_c_cell<c>_hz`` for the
    unit cells c = 1..(N-1)/2 (Eq. 6) and, with ``bo_excitation``, ``bo_period_s`` of the
    dominant eigenmode pair (``bloch.bo_from_modes``) with the frequencies and energy centres
    of its two modes (``bo_low_freq_hz``, ``bo_low_centre_particle``, ``bo_high_...``). ``contact`` is 1-based from the
    actuator for ``angle_deg`` and missing for a global parameter; ``derivative`` is in
    quantity units per parameter unit (per degree for angles).
    """
    modes = eigenmodes(chain)
    wsl = wsl_modes(chain, modes, criteria)
    pair = bo_pair(chain, bo_excitation, modes) if bo_excitation is not None else None
    n = np.arange(1, chain.n_particles + 1)
    centre = ((modes.shapes**2) * n[:, None]).sum(axis=0)
    rows: list[tuple[str, str, int | None, float, float]] = []
    for d in directions(chain, material, model):
        df, dc = eigen_derivatives(chain, modes, d)
        for label, i in wsl.items():
            rows.append((f"{label}_freq_hz", d.parameter, d.contact, float(modes.freq_hz[i]), float(df[i])))
            rows.append((f"{label}_centre_particle", d.parameter, d.contact, float(centre[i]), float(dc[i])))
        for name, (f, dfe) in band_edge_derivatives(chain, d).items():
            for c in range(f.size):
                rows.append((f"{name}_cell{c + 1}_hz", d.parameter, d.contact, float(f[c]), float(dfe[c])))
        if pair is not None:
            lo, hi = pair
            T = 1.0 / float(modes.freq_hz[hi] - modes.freq_hz[lo])
            rows.append(("bo_period_s", d.parameter, d.contact, T, float(-T**2 * (df[hi] - df[lo]))))
            for tag, i in (("low", lo), ("high", hi)):
                rows.append((f"bo_{tag}_freq_hz", d.parameter, d.contact, float(modes.freq_hz[i]), float(df[i])))
                rows.append((f"bo_{tag}_centre_particle", d.parameter, d.contact, float(centre[i]), float(dc[i])))
    t = pd.DataFrame(rows, columns=list(COLUMNS))
    t["contact"] = t["contact"].astype("Int64")
    order = {q: i for i, q in enumerate(dict.fromkeys(t["quantity"]))}
    t["_q"] = t["quantity"].map(order)
    t["_p"] = t["parameter"].map({p: i for i, p in enumerate(PARAMETERS)})
    return t.sort_values(["_q", "_p", "contact"], kind="stable").drop(columns=["_q", "_p"]).reset_index(drop=True)


def angle_gradients(table: pd.DataFrame, quantities: Sequence[str] | None = None
                    ) -> tuple[list[str], NDArray[np.float64], NDArray[np.float64]]:
    """(quantities, nominal values (Q,), gradient (Q, N-1) per degree) of the angle rows of a
    ``sensitivity_table``; contacts in order 1..N-1."""
    a = table[table["parameter"] == "angle_deg"]
    qs = list(dict.fromkeys(a["quantity"])) if quantities is None else list(quantities)
    missing = [q for q in qs if q not in set(a["quantity"])]
    if missing:
        raise ValueError(f"no sensitivity rows for {missing}; the table has {sorted(set(a['quantity']))}")
    grads, vals = [], []
    for q in qs:
        r = a[a["quantity"] == q].sort_values("contact")
        grads.append(r["derivative"].to_numpy(float))
        vals.append(float(r["value"].iloc[0]))
    return qs, np.asarray(vals), np.vstack(grads)
