"""Actuator displacement u0(t) (paper Sec. II, Eq. 6a): linear chirp and Gaussian-modulated sine.

Both are analytic in t, so any integrator can evaluate them between samples. Conventions:

* Chirp: u0 = A w(t) sin(2 pi (f_start t + (f_end - f_start) t^2 / (2 T))) for 0 <= t <= T,
  zero after; w is a raised-cosine ramp of length ``taper_s`` at both ends so that u0 and its
  slope start and end at zero (no spurious broadband kick).
* GMSP: u0 = A exp(-4 ln2 (t - t0)^2 / FWHM^2) sin(2 pi f_c (t - t0)); FWHM is the full width
  at half maximum of the Gaussian *amplitude* envelope (docs/paper_notes.md 9; paper: 0.82 ms), and
  sigma = FWHM / (2 sqrt(2 ln 2)). The centre t0 is ``delay_s`` (default 2 FWHM, where the
  envelope is 2^-16 = 1.5e-5 of its peak at t = 0); the pulse is taken to last until
  t0 + 2 FWHM (``end_s``), and ``integrate.simulate`` refuses a record that ends before that.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Chirp:
    amplitude_m: float
    f_start_hz: float = 5e3
    f_end_hz: float = 30e3
    sweep_s: float = 20e-3
    taper_s: float = 0.2e-3
    kind: str = "chirp"

    def __post_init__(self) -> None:
        _amplitude(self)
        _positive(self, "f_start_hz", "f_end_hz", "sweep_s")
        if not 0 <= 2 * self.taper_s <= self.sweep_s:
            raise ValueError(f"excitation.taper_s must lie in [0, sweep_s/2], got {self.taper_s!r}")

    @property
    def end_s(self) -> float:
        return self.sweep_s


@dataclass(frozen=True)
class GaussianPulse:
    """Gaussian-modulated sine pulse (GMSP) of displacement amplitude ``amplitude_m`` (m),
    carrier ``f_center_hz``, amplitude-envelope FWHM ``fwhm_s`` and centre ``delay_s`` (s after
    the start of the run, finite and >= 0; None: 2 FWHM, so the pulse starts from ~0 without a
    kick). A delay below ~2 FWHM starts the run inside the pulse (u0 jumps in slope at t = 0)."""

    amplitude_m: float
    f_center_hz: float
    fwhm_s: float = 0.82e-3
    delay_s: float | None = None  # centre t0 of the envelope; None: 2 FWHM (envelope 1.5e-5 of its peak at t=0)
    kind: str = "gmsp"

    def __post_init__(self) -> None:
        _amplitude(self)
        _positive(self, "f_center_hz", "fwhm_s")
        d = self.delay_s
        if d is not None and not (isinstance(d, (int, float)) and math.isfinite(d) and d >= 0):
            raise ValueError(f"excitation.delay_s (the pulse centre t0) must be a finite number >= 0 s, or None for "
                             f"2 FWHM = {2 * self.fwhm_s:.3g} s; got {d!r}")

    @property
    def sigma_s(self) -> float:
        return self.fwhm_s / (2.0 * math.sqrt(2.0 * math.log(2.0)))

    @property
    def t0_s(self) -> float:
        return 2.0 * self.fwhm_s if self.delay_s is None else float(self.delay_s)

    @property
    def end_s(self) -> float:
        return self.t0_s + 2.0 * self.fwhm_s


Excitation = Chirp | GaussianPulse


def actuator_displacement(exc: Excitation, t: ArrayLike) -> NDArray[np.float64]:
    """u0(t) in m for the excitation ``exc`` (vectorised over t)."""
    t = np.asarray(t, dtype=float)
    if isinstance(exc, Chirp):
        T = exc.sweep_s
        phase = 2 * np.pi * (exc.f_start_hz * t + (exc.f_end_hz - exc.f_start_hz) * t**2 / (2 * T))
        w = np.ones_like(t)
        if exc.taper_s > 0:
            r = exc.taper_s
            w = np.where(t < r, np.sin(np.pi * t / (2 * r)) ** 2, w)
            w = np.where(t > T - r, np.sin(np.pi * (T - t) / (2 * r)) ** 2, w)
        inside = (t >= 0) & (t <= T)
        return np.where(inside, exc.amplitude_m * w * np.sin(phase), 0.0)
    if isinstance(exc, GaussianPulse):
        s = t - exc.t0_s
        env = np.exp(-4 * math.log(2.0) * s**2 / exc.fwhm_s**2)
        return exc.amplitude_m * env * np.sin(2 * np.pi * exc.f_center_hz * s)
    raise TypeError(f"unknown excitation {exc!r}")


def drive_max_frequency_hz(exc: Excitation) -> float:
    """Highest frequency the actuator puts in: the chirp's end (or start) frequency, or the
    pulse centre plus 3/FWHM (the Gaussian spectrum there is down by ~ exp(-3.6^2)). Sets the
    accuracy step of the stiffness test and the grouping of lock-step batches."""
    if isinstance(exc, Chirp):
        return max(exc.f_start_hz, exc.f_end_hz)
    if isinstance(exc, GaussianPulse):
        return exc.f_center_hz + 3.0 / exc.fwhm_s
    raise TypeError(f"unknown excitation {exc!r}; expected excitation.Chirp or GaussianPulse")


def with_amplitude(exc: Excitation, amplitude_m: float) -> Excitation:
    """The same excitation with another displacement amplitude."""
    return replace(exc, amplitude_m=float(amplitude_m))


def _amplitude(obj: object) -> None:
    a = getattr(obj, "amplitude_m")
    if not (math.isfinite(a) and a >= 0):
        raise ValueError(f"excitation amplitude must be finite and >= 0 m, got {a!r}")


def _positive(obj: object, *names: str) -> None:
    for n in names:
        v = getattr(obj, n)
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"excitation.{n} must be positive and finite, got {v!r}")
