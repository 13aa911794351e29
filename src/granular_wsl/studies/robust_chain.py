"""The linear chain under angle errors, fast: the pieces of the robust Fig. 5 design
(``studies.robust_design``) that turn angles into the design search's quantities.

Localisation range on the linear chain. As in ``design.evaluate_design``, the shortest run of
particles holding ``fraction`` of the time-averaged energy after the pulse, from the modal
response of ``bloch.modal_response``; here the time average over [end of pulse, duration] is
taken in closed form (``mean_particle_energy``) instead of on samples, which makes each chain a
few eigen-sized matrix products.

The BO period and its pair are those of ``bloch.bo_from_modes`` with the pulse spectrum
tabulated once (``PulseTransform``); the angle gradients those of ``analysis.sensitivity``
for one contact at a time (``pair_gradients``).

Many chains at once. ``chain_metrics_stack`` and ``pair_gradients_stack`` are ``chain_metrics``
and ``pair_gradients`` of M chains of one length (angles (M, N-1)): Eq. (2) over the whole array
(``contact.hertz_beta_array``), the eigenmodes in one LAPACK call (``linear.stacked_eigenmodes``,
the bits of ``eigenmodes``), the closed-form energies and the pair as stacked array operations.
The Monte Carlo and the objective table run through them; the objective table's rounded angles
come from ``rounded_design_angles`` (all designs' roots of Eq. (2) at once, checked against the
rounding boundaries).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..analysis import bloch
from ..analysis.sensitivity import dbeta_dalpha
from ..physics.chain import Chain
from ..physics.contact import Eccentricity, hertz_beta, hertz_beta_array
from ..physics.excitation import GaussianPulse, actuator_displacement
from ..physics.linear import ChainStack, Eigenmodes, StackedModes, eigenmodes, stacked_eigenmodes
from ..physics.params import Material
from .design import (
    ALPHA_MIN_DEG,
    DesignSpec,
    angle_for_stiffness,
    design_angles,
    round_angles,
    stiffness_for_band_edge,
    stiffness_of_angle,
)
from .angle_errors import misset_angles
from .linear_response import ChainSetup, PulseTransform

__all__ = ["PulseTransform", "ChainSetup", "mean_particle_energy", "bo_pair", "chain_metrics", "pair_gradients",
           "setting_variance", "monte_carlo", "StackMetrics", "chain_metrics_stack",
           "pair_gradients_stack", "rounded_design_angles"]


#: a rounded angle is taken from the fast roots only this far (deg) from a rounding boundary
ROUNDING_MARGIN_DEG = 1e-9


def rounded_design_angles(specs: Sequence[DesignSpec], material: Material, precompression_N: float,
                          model: Eccentricity, resolutions_deg: Sequence[float]
                          ) -> list[dict[float, NDArray[np.float64]] | ValueError]:
    """``design.round_angles(design.design_angles(spec, rounded=False), r)`` of each design at each resolution r,
    its ValueError in its place if the contact law cannot realise it; many designs at once.

    Rounding needs the exact angle only to the side of a rounding boundary: the graded angles
    come from ``_roots_of_beta`` (all at once, to < 1e-12 deg of the root), and where one lies
    within ROUNDING_MARGIN_DEG of a boundary (a multiple of r plus r/2) ``design_angles``' own
    root (``design.angle_for_stiffness``) replaces it. That root is itself within 1e-12 deg of the root, so every
    rounded angle equals that of ``design_angles`` (tested)."""
    out: list[dict[float, NDArray[np.float64]] | ValueError] = [ValueError("not evaluated")] * len(specs)
    k90 = stiffness_of_angle(90.0, material, precompression_N, model)
    kmax = stiffness_of_angle(ALPHA_MIN_DEG, material, precompression_N, model)
    rows, targets = [], []
    for i, spec in enumerate(specs):
        k_h = stiffness_for_band_edge(spec.target_f_b_hz(), material.mass)
        k_s = stiffness_of_angle(spec.soft_angle_deg, material, precompression_N, model)
        if np.any(k_h < k_s) or np.any(~np.isfinite(k_h)) or np.any(k_h < k90 * (1 - 1e-12)) or np.any(k_h >= kmax):
            try:  # the message naming the design, cell and contact
                design_angles(spec, material, precompression_N, model, rounded=False)
            except ValueError as err:
                out[i] = err
                continue
        rows.append(i)
        targets.append(k_h)
    if not rows:
        return out
    k = np.concatenate(targets)
    angle = np.full(k.size, 90.0)
    solve = k > k90
    log_beta = np.log((k[solve] / (1.5 * precompression_N ** (1.0 / 3.0))) ** 1.5)
    angle[solve] = _roots_of_beta(log_beta, material, model)
    start = 0
    for i, k_h in zip(rows, targets):
        spec = specs[i]
        exact = np.full(spec.n_contacts, float(spec.soft_angle_deg))
        exact[spec.graded_index] = angle[start:start + k_h.size]
        start += k_h.size
        per: dict[float, NDArray[np.float64]] = {}
        for r in resolutions_deg:
            x = exact[spec.graded_index] / float(r)
            near = np.abs(x - np.floor(x) - 0.5) * float(r) < ROUNDING_MARGIN_DEG
            a = exact.copy()
            if near.any():
                a[spec.graded_index[near]] = [angle_for_stiffness(float(kk), material, float(precompression_N), model)
                                              for kk in k_h[near]]
            per[float(r)] = round_angles(a, float(r))
        out[i] = per
    return out


def _roots_of_beta(log_beta: NDArray[np.float64], material: Material, model: Eccentricity) -> NDArray[np.float64]:
    """The angles (deg) with log beta(alpha) = log_beta (each strictly between beta(90 deg) and
    beta(ALPHA_MIN_DEG): bracketed, and beta decreases strictly), all at once: the Illinois
    variant of regula falsi in log alpha (nearly linear: beta ~ alpha^(-1/2) at small angles) on
    ``contact.hertz_beta_array``, until the bracket is 1e-12 deg wide."""
    def f(log_a: NDArray[np.float64]) -> NDArray[np.float64]:
        a = np.clip(np.exp(log_a), ALPHA_MIN_DEG, 90.0)  # exp(log 90) may round above 90
        return np.log(hertz_beta_array(a, material, model)) - log_beta[todo]

    n = log_beta.size
    lo, hi = np.full(n, math.log(ALPHA_MIN_DEG)), np.full(n, math.log(90.0))
    f_lo = np.log(hertz_beta(ALPHA_MIN_DEG, material, model)) - log_beta  # > 0
    f_hi = np.log(hertz_beta(90.0, material, model)) - log_beta  # < 0
    side = np.zeros(n, dtype=np.int8)
    x = np.exp(0.5 * (lo + hi))
    for _ in range(200):
        todo = np.flatnonzero(np.exp(hi) - np.exp(lo) > 1e-12)
        if not todo.size:
            break
        c = hi[todo] - f_hi[todo] * (hi[todo] - lo[todo]) / (f_hi[todo] - f_lo[todo])
        c = np.clip(c, lo[todo], hi[todo])
        fc = f(c)
        x[todo] = np.exp(c)
        done = fc == 0
        up = fc < 0  # c replaces hi (beta below the target: the root is at a smaller angle)
        for mask, (end, f_end, other_f, tag) in ((up, (hi, f_hi, f_lo, 1)), (~up, (lo, f_lo, f_hi, -1))):
            idx = todo[mask]
            end[idx], f_end[idx] = c[mask], fc[mask]
            other_f[idx[side[idx] == tag]] /= 2.0  # the other end kept twice: halve it (Illinois)
            side[idx] = tag
        lo[todo[done]] = hi[todo[done]] = c[done]
    else:  # pragma: no cover - the bracket halves at least every other step
        raise RuntimeError("_roots_of_beta did not converge")
    return x


def _window_mean(s: NDArray[np.complex128], t0: float, t1: float) -> NDArray[np.complex128]:
    """(1/(t1-t0)) int_t0^t1 exp(s t) dt, elementwise (the limit 1 at s = 0)."""
    T = t1 - t0
    x = s * T
    small = np.abs(x) < 1e-8
    xs = np.where(small, 1.0, x)
    return np.exp(s * t0) * np.where(small, 1.0 + x / 2, np.expm1(xs) / xs)


def mean_particle_energy(chain: Chain, exc: GaussianPulse, damping_tau_s: float | None, t0_s: float,
                         t1_s: float, modes: Eigenmodes | None = None, pulse: PulseTransform | None = None,
                         dt_quad_s: float = 1e-6) -> NDArray[np.float64]:
    """Time average over [t0_s, t1_s] (after the pulse) of ``bloch.particle_energy`` of the
    linearised chain's response, in J per particle, in closed form.

    After the pulse q_i = Im(A_i e^{lambda_i t}), qdot_i = Im(lambda_i A_i e^{lambda_i t}) with
    A_i = Z_i / (m w_i) and lambda_i = -gamma + i w_i (``bloch.modal_response``); the mean of
    Im(x_i) Im(y_j) is (Re<x_i conj(y_j)> - Re<x_i y_j>)/2, each mean an exponential integral.
    Z_i by the trapezoid rule on ``dt_quad_s`` as in ``bloch.modal_response``, or from the
    tabulated ``pulse`` (its damping must be ``damping_tau_s``).
    """
    if t0_s < exc.end_s - 1e-12 or not t1_s > t0_s:
        raise ValueError(f"mean_particle_energy: need end of pulse {exc.end_s:.6g} s <= t0 < t1, "
                         f"got t0 = {t0_s!r} s, t1 = {t1_s!r} s")
    modes = eigenmodes(chain) if modes is None else modes
    gamma = 0.0 if damping_tau_s is None else 0.5 / damping_tau_s
    w = np.sqrt((2 * np.pi * modes.freq_hz) ** 2 - gamma**2)
    if pulse is None:
        s = np.arange(0.0, exc.end_s + dt_quad_s / 2, dt_quad_s)
        g = np.trapezoid(np.exp(np.outer(gamma - 1j * w, s)) * actuator_displacement(exc, s), s, axis=1)
    else:
        g = pulse.forcing(w)
    lam = -gamma + 1j * w
    A = chain.k_actuator * modes.shapes[0] * g / (chain.mass * w)
    B = lam * A
    m_conj = _window_mean(lam[:, None] + np.conj(lam)[None, :], t0_s, t1_s)
    m_same = _window_mean(lam[:, None] + lam[None, :], t0_s, t1_s)

    def cov(x: NDArray[np.complex128]) -> NDArray[np.float64]:  # <Im(x_i e^..) Im(x_j e^..)>
        return 0.5 * (np.real(np.outer(x, np.conj(x)) * m_conj) - np.real(np.outer(x, x) * m_same))

    P = modes.shapes
    kin = 0.5 * chain.mass * np.einsum("ni,ij,nj->n", P, cov(B), P)
    D = P[:-1] - P[1:]  # relative displacement of each contact, per mode
    Q = cov(A)
    pot = 0.5 * chain.k * np.einsum("ci,ij,cj->c", D, Q, D)
    e = kin.copy()
    e[:-1] += 0.5 * pot
    e[1:] += 0.5 * pot
    e[0] += 0.5 * chain.k_actuator * float(P[0] @ Q @ P[0])
    e[-1] += 0.5 * chain.k_wall * float(P[-1] @ Q @ P[-1])
    return e


def bo_pair(chain: Chain, modes: Eigenmodes, pulse: PulseTransform) -> tuple[int, int, float]:
    """(low, high, T_B) of the dominant pair (``bloch.dominant_pair``) with the tabulated |U0|:
    c_i = k_a |phi_i(1)| |U0(f_i)| / m."""
    c = chain.k_actuator * np.abs(modes.shapes[0]) * pulse.drive(modes.freq_hz) / chain.mass
    lo, hi = bloch.dominant_pair(c, modes)
    return lo, hi, 1.0 / float(modes.freq_hz[hi] - modes.freq_hz[lo])


def chain_metrics(chain: Chain, setup: ChainSetup, modes: Eigenmodes | None = None) -> dict[str, float]:
    """Localisation range (closed-form mean energy), eigenmode BO period and the energy centres
    of the dominant pair's two modes (0-based indices mode_low, mode_high) of one chain."""
    modes = eigenmodes(chain) if modes is None else modes
    exc = setup.excitation
    e = mean_particle_energy(chain, exc, setup.damping_tau_s, exc.end_s, setup.duration_s, modes, setup.pulse)
    first, last = bloch.localisation_range(e[None, :], setup.fraction)
    lo, hi, period = bo_pair(chain, modes, setup.pulse)
    n = np.arange(1, chain.n_particles + 1)
    centre = (n[:, None] * modes.shapes**2).sum(axis=0)
    return {"loc_first_particle": float(first), "loc_last_particle": float(last), "bo_period_s": period,
            "bo_low_centre_particle": float(centre[lo]), "bo_high_centre_particle": float(centre[hi]),
            "mode_low": float(lo), "mode_high": float(hi)}


@functools.lru_cache(maxsize=4096)
def _dbeta_dalpha(alpha_deg: float, material: Material, model: Eccentricity) -> float:
    """``sensitivity.dbeta_dalpha``, memoised: rounded designs repeat the same few angles."""
    return dbeta_dalpha(alpha_deg, material, model)


def pair_gradients(chain: Chain, setup: ChainSetup, lo: int, hi: int, modes: Eigenmodes | None = None
                   ) -> NDArray[np.float64]:
    """(3, N-1) angle gradients (per degree) of T_B = 1/(f_hi - f_lo) and of the energy centres
    of modes lo and hi, the pair held fixed: the eigenvalue and Nelson perturbations of
    ``analysis.sensitivity`` specialised to one contact, whose dK = dk_j d_j d_j^T with
    d_j = e_j - e_{j+1}, so phi_s^T dK phi_r = dk_j D_js D_jr (D = relative mode displacement
    of each contact); dk_j = 2/3 k_j / beta_j d beta/d alpha (``sensitivity.dbeta_dalpha``)."""
    modes = eigenmodes(chain) if modes is None else modes
    P = modes.shapes
    D = P[:-1] - P[1:]  # (contacts, modes)
    dk = np.array([(2.0 / 3.0) * k / b * _dbeta_dalpha(float(a), setup.material, setup.model)
                   for k, b, a in zip(chain.k, chain.beta, chain.angles_deg)])
    lam = chain.mass * (2 * np.pi * modes.freq_hz) ** 2
    n = np.arange(1, chain.n_particles + 1)
    X = P.T @ (n[:, None] * P)
    out = []
    for r in (lo, hi):
        df = modes.freq_hz[r] / 2.0 * dk * D[:, r] ** 2 / lam[r]
        gap = lam[r] - lam
        gap[r] = np.inf
        dc = 2.0 * dk * D[:, r] * (D @ (X[r] / gap))
        out.append((df, dc))
    T = 1.0 / float(modes.freq_hz[hi] - modes.freq_hz[lo])
    return np.vstack([-T**2 * (out[1][0] - out[0][0]), out[0][1], out[1][1]])


def setting_variance(chain: Chain, setup: ChainSetup, resolution_deg: float, metrics: Mapping[str, float],
                     modes: Eigenmodes | None = None) -> dict[str, float]:
    """First-order variances of T_B (s^2) and of the BO pair's mode centres (particles^2) under
    independent errors uniform in +-r/2 on every contact, sum_j g_j^2 r^2 / 12, for the pair
    of ``metrics`` (``chain_metrics``), held fixed as in ``analysis.sensitivity``."""
    g = pair_gradients(chain, setup, int(metrics["mode_low"]), int(metrics["mode_high"]), modes)
    var = (g**2).sum(axis=1) * resolution_deg**2 / 12.0
    return {"var_bo_period_s2": float(var[0]), "var_bo_low_centre": float(var[1]),
            "var_bo_high_centre": float(var[2])}


def monte_carlo(angles_deg: NDArray[np.float64], errors_deg: NDArray[np.float64], setup: ChainSetup) -> pd.DataFrame:
    """``chain_metrics`` of every mis-set chain (angles + errors, folded into (0, 90]), with
    ``bo_pair_changed`` = 1 where the dominant pair is not the unperturbed chain's modes."""
    base = np.asarray(angles_deg, float)
    got = chain_metrics_stack(np.vstack([base[None, :], misset_angles(base, errors_deg)]), setup)
    m = got.table()
    pair0 = (m.at[0, "mode_low"], m.at[0, "mode_high"])
    m = m.iloc[1:].reset_index(drop=True)
    m.insert(0, "sample", np.arange(len(m)))
    m["bo_pair_changed"] = ((m["mode_low"] != pair0[0]) | (m["mode_high"] != pair0[1])).astype(float)
    return m


@dataclass(frozen=True)
class StackMetrics:
    """``chain_metrics`` of M chains (each array (M,)), with their stack and eigenmodes."""

    loc_first_particle: NDArray[np.int64]
    loc_last_particle: NDArray[np.int64]
    bo_period_s: NDArray[np.float64]
    bo_low_centre_particle: NDArray[np.float64]
    bo_high_centre_particle: NDArray[np.float64]
    mode_low: NDArray[np.int64]
    mode_high: NDArray[np.int64]
    stack: ChainStack
    modes: StackedModes

    def table(self) -> pd.DataFrame:
        """One row per chain, the columns (and float values) of ``chain_metrics``."""
        return pd.DataFrame({k: getattr(self, k).astype(float) for k in METRICS})

    def row(self, i: int) -> dict[str, float]:
        """``chain_metrics`` of chain i."""
        return {k: float(getattr(self, k)[i]) for k in METRICS}


#: the keys of ``chain_metrics``, in its order
METRICS = ("loc_first_particle", "loc_last_particle", "bo_period_s", "bo_low_centre_particle",
           "bo_high_centre_particle", "mode_low", "mode_high")
#: chains evaluated together by ``chain_metrics_stack`` (its (M, N, N) arrays stay small)
CHUNK = 512


def chain_metrics_stack(angles_deg: NDArray[np.float64], setup: ChainSetup) -> StackMetrics:
    """``chain_metrics`` of the chains of the rows of ``angles_deg`` (M, N-1), in chunks of
    ``CHUNK``: the same formulas as array operations over the stack (module docstring)."""
    angles = np.atleast_2d(np.asarray(angles_deg, float))
    parts = [_metrics_stack(angles[i:i + CHUNK], setup) for i in range(0, angles.shape[0], CHUNK)]
    if len(parts) == 1:
        return parts[0]
    cat = {k: np.concatenate([getattr(p, k) for p in parts]) for k in METRICS}
    stack = ChainStack(np.vstack([p.stack.k for p in parts]), setup.material.mass, setup.boundary.k_actuator,
                       setup.boundary.k_wall)
    modes = StackedModes(*(np.concatenate([getattr(p.modes, f) for p in parts])
                           for f in ("freq_hz", "shapes", "freq_uncertainty_hz")))
    return StackMetrics(**cat, stack=stack, modes=modes)


def _metrics_stack(angles: NDArray[np.float64], setup: ChainSetup) -> StackMetrics:
    stack = setup.stack(angles)
    modes = stacked_eigenmodes(stack)
    exc = setup.excitation
    e = _mean_particle_energy_stack(stack, modes, setup.damping_tau_s, exc.end_s, setup.duration_s, setup.pulse)
    first, last = bloch.localisation_ranges(e, setup.fraction)
    lo, hi = bloch.bo_pairs(stack, modes, setup.pulse.drive(modes.freq_hz))
    rows = np.arange(stack.n_chains)
    period = 1.0 / (modes.freq_hz[rows, hi] - modes.freq_hz[rows, lo])
    n = np.arange(1, stack.n_particles + 1)
    centre = (n[None, :, None] * modes.shapes**2).sum(axis=1)  # (M, modes)
    return StackMetrics(first, last, period, centre[rows, lo], centre[rows, hi], lo, hi, stack, modes)


def _window_means(lam: NDArray[np.complex128], t0: float, t1: float) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """``_window_mean`` of lam_i + conj(lam_j) and of lam_i + lam_j for every chain, (M, N, N) each:
    (e^{s t1} - e^{s t0}) / (s T) with e^{s t} = e^{lam_i t} e^{lam_j t} (or its conjugate), N
    exponentials per chain instead of 2 N^2. Where |s T| < 1/2 (only without damping: a mode with
    itself, near-degenerate modes) the difference would cancel digits, and ``_window_mean`` is used."""
    T = t1 - t0
    e0, e1 = np.exp(lam * t0), np.exp(lam * t1)

    def mean(s: NDArray[np.complex128], a0: NDArray[np.complex128], a1: NDArray[np.complex128]) -> NDArray[np.complex128]:
        near = np.abs(s * T) < 0.5
        out = (a1 - a0) / np.where(near, 1.0, s * T)
        if near.any():
            out[near] = _window_mean(s[near], t0, t1)
        return out

    conj = (lam[:, :, None] + np.conj(lam)[:, None, :], e0[:, :, None] * np.conj(e0)[:, None, :],
            e1[:, :, None] * np.conj(e1)[:, None, :])
    same = (lam[:, :, None] + lam[:, None, :], e0[:, :, None] * e0[:, None, :], e1[:, :, None] * e1[:, None, :])
    return mean(*conj), mean(*same)


def _mean_particle_energy_stack(stack: ChainStack, modes: StackedModes, damping_tau_s: float | None, t0_s: float,
                                t1_s: float, pulse: PulseTransform) -> NDArray[np.float64]:
    """``mean_particle_energy`` (tabulated pulse) of every chain of the stack: (M, N), J."""
    gamma = 0.0 if damping_tau_s is None else 0.5 / damping_tau_s
    w = np.sqrt((2 * np.pi * modes.freq_hz) ** 2 - gamma**2)
    g = pulse.forcing(w)
    lam = -gamma + 1j * w
    A = stack.k_actuator * modes.shapes[:, 0, :] * g / (stack.mass * w)
    B = lam * A
    m_conj, m_same = _window_means(lam, t0_s, t1_s)

    def cov(x: NDArray[np.complex128]) -> NDArray[np.float64]:
        return 0.5 * (np.real(x[:, :, None] * np.conj(x)[:, None, :] * m_conj) - np.real(x[:, :, None] * x[:, None, :] * m_same))

    def quad(V: NDArray[np.float64], C: NDArray[np.float64]) -> NDArray[np.float64]:  # V_r C V_r^T for each row r
        return np.sum((V @ C) * V, axis=-1)

    P = modes.shapes
    kin = 0.5 * stack.mass * quad(P, cov(B))
    Q = cov(A)
    pot = 0.5 * stack.k * quad(P[:, :-1] - P[:, 1:], Q)
    e = kin.copy()
    e[:, :-1] += 0.5 * pot
    e[:, 1:] += 0.5 * pot
    ends = quad(P[:, [0, -1]], Q)
    e[:, 0] += 0.5 * stack.k_actuator * ends[:, 0]
    e[:, -1] += 0.5 * stack.k_wall * ends[:, 1]
    return e


def pair_gradients_stack(metrics: StackMetrics, angles_deg: NDArray[np.float64], setup: ChainSetup
                         ) -> NDArray[np.float64]:
    """``pair_gradients`` of every chain of ``metrics`` (its own pair), (M, 3, N-1)."""
    stack, modes = metrics.stack, metrics.modes
    P = modes.shapes
    D = P[:, :-1] - P[:, 1:]  # (M, contacts, modes)
    angles = np.asarray(angles_deg, float)
    beta = hertz_beta_array(angles, setup.material, setup.model)
    dbeta = np.array([_dbeta_dalpha(a, setup.material, setup.model) for a in angles.ravel().tolist()]).reshape(angles.shape)
    dk = (2.0 / 3.0) * stack.k / beta * dbeta
    lam = stack.mass * (2 * np.pi * modes.freq_hz) ** 2
    n = np.arange(1, stack.n_particles + 1)
    X = np.swapaxes(P, 1, 2) @ (n[None, :, None] * P)
    rows = np.arange(stack.n_chains)
    out = []
    for r in (metrics.mode_low, metrics.mode_high):
        Dr = D[rows, :, r]  # (M, contacts)
        df = modes.freq_hz[rows, r][:, None] / 2.0 * dk * Dr**2 / lam[rows, r][:, None]
        gap = lam[rows, r][:, None] - lam
        gap[rows, r] = np.inf
        dc = 2.0 * dk * Dr * (D @ (X[rows, r] / gap)[:, :, None])[:, :, 0]
        out.append((df, dc))
    T = 1.0 / (modes.freq_hz[rows, metrics.mode_high] - modes.freq_hz[rows, metrics.mode_low])
    return np.stack([-T[:, None] ** 2 * (out[1][0] - out[0][0]), out[0][1], out[1][1]], axis=1)
