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
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..analysis import bloch
from ..analysis.sensitivity import dbeta_dalpha
from ..physics.chain import Chain, build_chain
from ..physics.contact import Eccentricity
from ..physics.excitation import GaussianPulse, actuator_displacement
from ..physics.linear import Eigenmodes, eigenmodes
from ..physics.params import Boundary, Material
from .sweeps import fold_angle

__all__ = ["PulseTransform", "ChainSetup", "mean_particle_energy", "bo_pair", "chain_metrics", "pair_gradients",
           "setting_variance", "uniform_errors", "monte_carlo"]


class PulseTransform:
    """The two transforms of the actuator pulse u0 the linear response needs, tabulated once on a
    grid of ``step_hz`` and interpolated (cubic, real and imaginary parts):

    * |U0(f)| = |int u0(s) e^{-2 pi i f s} ds| (``bloch.drive_spectrum``), which picks the
      dominant BO pair (``bloch.bo_from_modes``);
    * G(w) = int u0(s) e^{(gamma - i w) s} ds, the modal forcing Z_i = k_a phi_i(1) G(w_i) of
      ``bloch.modal_response`` (w_i the damped angular frequency).

    Both vary on the scale 1/T of the pulse length T (300 Hz for the paper's GMSP), so a 20 Hz
    grid leaves a relative error ~(20/300)^4 ~ 2e-5 (the choice of ``studies.tolerance``'s
    tabulated drive spectrum; tests compare with the quadratures)."""

    def __init__(self, exc: GaussianPulse, damping_tau_s: float | None, f_max_hz: float,
                 step_hz: float = 20.0, dt_quad_s: float = 1e-6) -> None:
        from scipy.interpolate import CubicSpline

        self.gamma = 0.0 if damping_tau_s is None else 0.5 / float(damping_tau_s)
        s = np.arange(0.0, exc.end_s + dt_quad_s / 2, dt_quad_s)
        u0 = actuator_displacement(exc, s)
        n_fft = max(int(math.ceil(1.0 / (step_hz * dt_quad_s))), s.size)
        f = np.fft.rfftfreq(n_fft, dt_quad_s)
        keep = f <= f_max_hz + 2 * step_hz
        f = f[keep]
        # rectangle rule on the quadrature grid, by FFT; u0 is ~1e-7 of its peak at both ends of
        # the pulse, so it equals the trapezoid rule of bloch.drive_spectrum to that order
        u_hat = np.fft.rfft(u0, n_fft)[keep] * dt_quad_s
        g = np.fft.rfft(u0 * np.exp(self.gamma * s), n_fft)[keep] * dt_quad_s
        w = 2 * np.pi * f
        self._u = CubicSpline(f, np.abs(u_hat))
        self._g_re, self._g_im = CubicSpline(w, g.real), CubicSpline(w, g.imag)
        self.f_max_hz = float(f[-1])

    def _check(self, f_hz: NDArray[np.float64]) -> None:
        if np.max(f_hz) > self.f_max_hz:
            raise ValueError(f"mode at {np.max(f_hz):.6g} Hz beyond the tabulated pulse transform "
                             f"({self.f_max_hz:.6g} Hz). Fix: tabulate to a higher f_max_hz.")

    def drive(self, f_hz: NDArray[np.float64]) -> NDArray[np.float64]:
        self._check(f_hz)
        return np.abs(self._u(f_hz))

    def forcing(self, w_rad_s: NDArray[np.float64]) -> NDArray[np.complex128]:
        self._check(w_rad_s / (2 * np.pi))
        return self._g_re(w_rad_s) + 1j * self._g_im(w_rad_s)


@dataclass(frozen=True)
class ChainSetup:
    """What turns angles into a linear chain and its pulse response (the design search's settings)."""

    material: Material
    precompression_N: float
    boundary: Boundary
    excitation: GaussianPulse
    damping_tau_s: float | None
    duration_s: float
    fraction: float = 0.9
    model: Eccentricity = "approx"
    f_max_hz: float = 6.0e4  # highest mode frequency the tabulated pulse transform covers

    @classmethod
    def from_search(cls, search: Mapping[str, Any], material: Material, precompression_N: float,
                    boundary: Boundary, damping_tau_s: float | None, model: Eccentricity = "approx") -> "ChainSetup":
        """The settings of a ``designs.<name>.search`` block (as ``design.design_search_table``
        reads them: f_center_hz, fwhm_s, duration_s, fraction)."""
        exc = GaussianPulse(amplitude_m=1.0, f_center_hz=float(search["f_center_hz"]), fwhm_s=float(search["fwhm_s"]))
        return cls(material, float(precompression_N), boundary, exc, None if damping_tau_s is None else float(damping_tau_s),
                   float(search["duration_s"]), float(search["fraction"]), model)

    def chain(self, angles_deg: NDArray[np.float64], name: str = "robust") -> Chain:
        return build_chain(name, angles_deg, self.material, self.precompression_N, self.boundary, self.model)

    @functools.cached_property
    def pulse(self) -> PulseTransform:
        return PulseTransform(self.excitation, self.damping_tau_s, self.f_max_hz)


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
    """(low, high, T_B) of the dominant pair: the selection of ``bloch.bo_from_modes``
    (argmax |c_i c_j X_ij|, c_i = k_a |phi_i(1)| |U0(f_i)| / m) with the tabulated |U0|."""
    c = chain.k_actuator * np.abs(modes.shapes[0]) * pulse.drive(modes.freq_hz) / chain.mass
    n = np.arange(1, chain.n_particles + 1)
    A = np.abs(np.outer(c, c) * (modes.shapes.T @ (n[:, None] * modes.shapes)))
    np.fill_diagonal(A, 0.0)
    i, j = np.unravel_index(int(np.argmax(np.triu(A))), A.shape)
    lo, hi = (int(i), int(j)) if modes.freq_hz[i] < modes.freq_hz[j] else (int(j), int(i))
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


def uniform_errors(n_contacts: int, resolution_deg: float, n_samples: int, seed: int) -> NDArray[np.float64]:
    """(n_samples, n_contacts) setting errors uniform in +-r/2 from default_rng(seed): the same
    unit draws for every design and resolution (common random numbers)."""
    u = np.random.default_rng(int(seed)).uniform(-1.0, 1.0, size=(int(n_samples), int(n_contacts)))
    return u * (0.5 * float(resolution_deg))


def monte_carlo(angles_deg: NDArray[np.float64], errors_deg: NDArray[np.float64], setup: ChainSetup) -> pd.DataFrame:
    """``chain_metrics`` of every mis-set chain (angles + errors, folded into (0, 90]), with
    ``bo_pair_changed`` = 1 where the dominant pair is not the unperturbed chain's modes."""
    base = np.asarray(angles_deg, float)
    nominal = chain_metrics(setup.chain(base, "nominal"), setup)
    pair0 = (nominal["mode_low"], nominal["mode_high"])
    rows = []
    for s, err in enumerate(np.atleast_2d(errors_deg)):
        m = chain_metrics(setup.chain(fold_angle(base + err), f"sample{s}"), setup)
        rows.append({"sample": s, **m, "bo_pair_changed": float((m["mode_low"], m["mode_high"]) != pair0)})
    return pd.DataFrame(rows)
