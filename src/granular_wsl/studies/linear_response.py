"""The linearised chain (Eq. 5) under the design search's pulse, for many chains at once: the
settings (``ChainSetup``), the pulse's transforms tabulated once (``PulseTransform``, for the
robust design's closed-form energies) and the search's metrics of a stack of chains (``pulse_metrics``).

``pulse_metrics`` evaluates M chains of one length (angles (M, N-1)) together: Eq. (2) over the
array of angles (``contact.hertz_beta_array``), the eigenmodes in one LAPACK call
(``linear.stacked_eigenmodes``; both with the bits of ``build_chain`` and ``eigenmodes``), the
modal response after the pulse sampled every ``dt_s`` (``bloch.modal_response_stack``: exact for
Eq. 5 after the pulse), the localisation range of the time-averaged particle energy, the BO
period from the energy centre (periodogram zero padded 16 times) and from the dominant eigenmode
pair (the selection of ``bloch.bo_from_modes``), and the unit cells whose local optical band
(Eq. 6) contains the pulse's centre frequency.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..analysis import bloch
from ..physics.chain import Chain, build_chain, dimer_band_edges
from ..physics.contact import Eccentricity, hertz_beta_array, linear_stiffness
from ..physics.excitation import GaussianPulse, actuator_displacement
from ..physics.linear import ChainStack, stacked_eigenmodes
from ..physics.params import Boundary, Material

__all__ = ["PulseTransform", "ChainSetup", "pulse_metrics"]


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
    dt_s: float = 1.0e-5  # sampling step of the energy record of the design search (``pulse_metrics``)

    @classmethod
    def from_search(cls, search: Mapping[str, Any], material: Material, precompression_N: float,
                    boundary: Boundary, damping_tau_s: float | None, model: Eccentricity = "approx") -> "ChainSetup":
        """The settings of a ``designs.<name>.search`` block (as ``design.design_search_table``
        reads them: f_center_hz, fwhm_s, duration_s, dt_s, fraction)."""
        exc = GaussianPulse(amplitude_m=1.0, f_center_hz=float(search["f_center_hz"]), fwhm_s=float(search["fwhm_s"]))
        return cls(material, float(precompression_N), boundary, exc, None if damping_tau_s is None else float(damping_tau_s),
                   float(search["duration_s"]), float(search["fraction"]), model, dt_s=float(search["dt_s"]))

    def chain(self, angles_deg: NDArray[np.float64], name: str = "robust") -> Chain:
        return build_chain(name, angles_deg, self.material, self.precompression_N, self.boundary, self.model)

    def stack(self, angles_deg: NDArray[np.float64]) -> ChainStack:
        """The linear chains of the rows of ``angles_deg`` (M, N-1): ``chain`` of each, k only."""
        beta = hertz_beta_array(angles_deg, self.material, self.model)
        return ChainStack(linear_stiffness(beta, self.precompression_N), self.material.mass,
                          self.boundary.k_actuator, self.boundary.k_wall)

    @functools.cached_property
    def pulse(self) -> PulseTransform:
        return PulseTransform(self.excitation, self.damping_tau_s, self.f_max_hz)


def pulse_metrics(angles_deg: NDArray[np.float64], graded: Sequence[NDArray[np.int64]], setup: ChainSetup,
                  f_min_hz: float = 100.0, f_max_hz: float = 3000.0) -> list[dict[str, float]]:
    """The design search's metrics of the chains of the rows of ``angles_deg`` (M, N-1), all
    together (module docstring); ``graded[m]``: the graded contacts of chain m (0-based)."""
    angles = np.asarray(angles_deg, float)
    exc = setup.excitation
    stack = setup.stack(angles)
    k = stack.k
    modes = stacked_eigenmodes(stack)
    t = np.arange(exc.end_s, setup.duration_s + setup.dt_s / 2, setup.dt_s)
    u, v = bloch.modal_response_stack(stack, modes, exc, setup.damping_tau_s, t)
    e = bloch.particle_energy_stack(stack, u, v)
    first, last = bloch.localisation_ranges(e.mean(axis=2), setup.fraction)
    per = bloch.bo_periods_from_centres(t, bloch.energy_centres(e), exc.end_s, f_min_hz, f_max_hz, pad_factor=16)
    lo, hi = bloch.bo_pairs(stack, modes, bloch.drive_spectrum(exc, modes.freq_hz))
    rows_m = np.arange(stack.n_chains)
    eigen_period = 1.0 / (modes.freq_hz[rows_m, hi] - modes.freq_hz[rows_m, lo])
    # Eq. (6) band edges of the disjoint unit cells (contacts 2c-1, 2c), as achieved_band_edges
    k1, k2 = k[:, :-1][:, ::2], k[:, 1:][:, ::2]
    _, wb, wc = dimer_band_edges(np.minimum(k1, k2), np.maximum(k1, k2), stack.mass)
    f_c = float(getattr(exc, "f_center_hz", float("nan")))
    in_band = (wb / (2 * np.pi) <= f_c) & (f_c <= wc / (2 * np.pi))
    rows: list[dict[str, float]] = []
    for m, graded_m in enumerate(graded):
        band = np.flatnonzero(in_band[m]) + 1
        rows.append({"n_in_band_cells": float(band.size),
                     "in_band_first_particle": float(2 * band.min()) if band.size else float("nan"),
                     "in_band_last_particle": float(2 * band.max()) if band.size else float("nan"),
                     "loc_first_particle": float(first[m]), "loc_last_particle": float(last[m]),
                     "bo_period_s": float(per.period_s[m]), "bo_period_uncertainty_s": float(per.uncertainty_s[m]),
                     "bo_period_eigen_s": float(eigen_period[m]), "min_angle_deg": float(angles[m].min()),
                     "max_graded_angle_deg": float(angles[m, graded_m].max())})
    return rows
