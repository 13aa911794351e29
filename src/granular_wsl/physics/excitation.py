"""The excitations of the chain: what moves it at t = 0 and after (paper Sec. II, Eq. 6a).

Every kind is one frozen dataclass derived from :class:`Excitation` and registered by its
``kind`` in :data:`EXCITATIONS` (the only list of kinds; ``Excitation.from_config`` builds one
from a scene's ``excitation`` mapping). A kind owns its actuator displacement u0(t), its end time,
its highest frequency, the particle-1 velocity it starts the run with, the displacement scale of
the response (the integrators' absolute tolerances) and the numbers the compiled drive reads
(``compiled_params``); ``integrate.compiled`` maps the kind name to its compiled code.

* Chirp: u0 = A w(t) sin(2 pi (f_start t + (f_end - f_start) t^2 / (2 T))) for 0 <= t <= T,
  zero after; w is a raised-cosine ramp of length ``taper_s`` at both ends so that u0 and its
  slope start and end at zero (no spurious broadband kick).
* GMSP: u0 = A exp(-4 ln2 (t - t0)^2 / FWHM^2) sin(2 pi f_c (t - t0)); FWHM is the full width
  at half maximum of the Gaussian *amplitude* envelope (docs/paper_notes.md 9; paper: 0.82 ms), and
  sigma = FWHM / (2 sqrt(2 ln 2)). The centre t0 is ``delay_s`` (default 2 FWHM, where the
  envelope is 2^-16 = 1.5e-5 of its peak at t = 0); the pulse is taken to last until
  t0 + 2 FWHM (``end_s``), and ``integrate.simulate`` refuses a record that ends before that.
* Impact: particle 1 starts with velocity v toward the wall, every other particle at rest, and
  the actuator does not move (u0 = 0): a striker's momentum handed to the first particle.
  The actuator spring (6a) stays in the equations: as particle 1 moves into the chain it unloads
  (its force F0 (1 - u_1 / delta_a) falls) and it opens once u_1 > delta_a (a one-sided contact:
  it then carries no force and the end is free until particle 1 comes back).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, ClassVar, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["EXCITATIONS", "PULSE_TAIL_FWHM", "Chirp", "Excitation", "GaussianPulse", "Impact",
           "actuator_displacement", "drive_max_frequency_hz", "with_amplitude"]

#: a Gaussian pulse lasts until t0 + PULSE_TAIL_FWHM FWHM (``GaussianPulse.end_s``): its envelope
#: exp(-4 ln2 (t - t0)^2 / FWHM^2) is then 2^-16 = 1.5e-5 of its peak. The config gate and
#: ``integrate.simulate`` both refuse a record that ends before.
PULSE_TAIL_FWHM = 2.0

#: every excitation kind by its ``kind`` name (filled by :class:`Excitation`'s subclasses)
EXCITATIONS: dict[str, type[Excitation]] = {}


class Excitation:
    """Base of the excitation kinds. A subclass is a frozen dataclass with a ``kind`` field whose
    default names it (the key of :data:`EXCITATIONS` and of the scene config's ``kind``)."""

    kind: str
    #: whether the excitation reaches every mode of the chain whatever its own frequencies (an
    #: initial velocity): the stiffness test then takes the chain's top mode as the fastest motion
    broadband: ClassVar[bool] = False
    #: whether the actuator moves (u0 != 0): a scene then sets the displacement amplitude by its
    #: ``excitation.amplitude`` (``pipeline.scene``); otherwise the kind's own keys set its strength
    actuated: ClassVar[bool] = True

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        name = cls.__dict__.get("kind")
        if not isinstance(name, str):
            raise TypeError(f"{cls.__name__}: an excitation kind needs a field `kind: str = \"<name>\"`")
        if name in EXCITATIONS:
            raise TypeError(f"{cls.__name__}: excitation kind {name!r} is already {EXCITATIONS[name].__name__}")
        fields = {k for c in cls.__mro__ for k in getattr(c, "__annotations__", {})}
        if cls.actuated and "amplitude_m" not in fields:
            raise TypeError(f"{cls.__name__}: an actuated excitation kind (actuated = True) needs a field "
                            "`amplitude_m: float` (the displacement amplitude the scenes set, ``with_amplitude``); "
                            "a kind that does not move the actuator sets `actuated: ClassVar[bool] = False`")
        EXCITATIONS[name] = cls

    def displacement(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """u0(t), m, vectorised over t."""
        raise NotImplementedError

    @property
    def end_s(self) -> float:
        """When the actuator is done: u0 = 0 (to the kind's stated precision) afterwards, s."""
        raise NotImplementedError

    @property
    def reference_time_s(self) -> float:
        """When the drive is at full strength (the arrival bound of ``physics.motion``), s."""
        return 0.0

    def max_frequency_hz(self) -> float:
        """Highest frequency the actuator puts in, Hz (the sampling check, the stiffness test's
        accuracy step, the grouping of lock-step batches)."""
        raise NotImplementedError

    @property
    def initial_velocity_m_per_s(self) -> float:
        """Velocity of particle 1 at t = 0 (every other particle, and every displacement, is 0)."""
        return 0.0

    def displacement_scale_m(self, omega_max_rad_s: float) -> float:
        """Displacement scale of the response, m: the integrators' absolute tolerances are
        atol times it (u) and atol times it times omega_max (v). A drive: its amplitude (every
        actuated kind has ``amplitude_m``, checked when the class is made)."""
        return abs(self.amplitude_m)  # type: ignore[attr-defined]

    def compiled_params(self) -> tuple[float, float, float, float, float]:
        """The five numbers after the kind code that the compiled drive reads (layout in
        ``integrate.compiled``): the displacement amplitude, then four of the kind's own."""
        raise NotImplementedError

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], wsl_freqs: Mapping[str, float] | None = None,
                    where: str = "excitation") -> Excitation:
        """The excitation a config mapping describes (its ``kind`` picks the class; keys as in
        ``workflow/schemas/scene.schema.yaml``). A drive's displacement amplitude is 1 m (the
        pipeline scales it, ``pipeline.scene``). ``wsl_freqs``: label -> Hz for a 'WSLn'
        frequency; ``where`` names the mapping in messages."""
        kind = cfg.get("kind")
        if cls is Excitation:
            if kind not in EXCITATIONS:
                raise ValueError(f"{where}.kind = {kind!r}: not an excitation kind. Fix: one of {sorted(EXCITATIONS)}")
            return EXCITATIONS[kind].from_config(cfg, wsl_freqs, where)
        raise NotImplementedError


@dataclass(frozen=True)
class Chirp(Excitation):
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

    @property
    def reference_time_s(self) -> float:
        """The end of the taper."""
        return float(self.taper_s)

    def max_frequency_hz(self) -> float:
        """The end (or start) frequency."""
        return max(self.f_start_hz, self.f_end_hz)

    def displacement(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        T = self.sweep_s
        phase = 2 * np.pi * (self.f_start_hz * t + (self.f_end_hz - self.f_start_hz) * t**2 / (2 * T))
        w = np.ones_like(t)
        if self.taper_s > 0:
            r = self.taper_s
            w = np.where(t < r, np.sin(np.pi * t / (2 * r)) ** 2, w)
            w = np.where(t > T - r, np.sin(np.pi * (T - t) / (2 * r)) ** 2, w)
        inside = (t >= 0) & (t <= T)
        return np.where(inside, self.amplitude_m * w * np.sin(phase), 0.0)

    def compiled_params(self) -> tuple[float, float, float, float, float]:
        return (self.amplitude_m, self.f_start_hz, self.f_end_hz, self.sweep_s, self.taper_s)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], wsl_freqs: Mapping[str, float] | None = None,
                    where: str = "excitation") -> Chirp:
        return cls(amplitude_m=1.0, f_start_hz=float(cfg["f_start_hz"]), f_end_hz=float(cfg["f_end_hz"]),
                   sweep_s=float(cfg["sweep_s"]), taper_s=float(cfg["taper_s"]))


@dataclass(frozen=True)
class GaussianPulse(Excitation):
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
        """t0 + PULSE_TAIL_FWHM FWHM: where the envelope has fallen to 2^-16 of its peak."""
        return self.t0_s + PULSE_TAIL_FWHM * self.fwhm_s

    @property
    def reference_time_s(self) -> float:
        """The envelope's peak t0."""
        return float(self.t0_s)

    def max_frequency_hz(self) -> float:
        """The centre plus 3/FWHM (the Gaussian spectrum there is down by ~ exp(-3.6^2))."""
        return self.f_center_hz + 3.0 / self.fwhm_s

    def displacement(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        s = t - self.t0_s
        env = np.exp(-4 * math.log(2.0) * s**2 / self.fwhm_s**2)
        return self.amplitude_m * env * np.sin(2 * np.pi * self.f_center_hz * s)

    def compiled_params(self) -> tuple[float, float, float, float, float]:
        return (self.amplitude_m, self.f_center_hz, self.fwhm_s, self.t0_s, 0.0)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], wsl_freqs: Mapping[str, float] | None = None,
                    where: str = "excitation") -> GaussianPulse:
        fc = cfg["f_center_hz"]
        if isinstance(fc, str):
            if not wsl_freqs or fc not in wsl_freqs:
                raise ValueError(f"{where}.f_center_hz = {fc!r}: the chain has no such WSL (found "
                                 f"{sorted(wsl_freqs or {})}). Fix: give the centre frequency in Hz.")
            fc = wsl_freqs[fc]
        return cls(amplitude_m=1.0, f_center_hz=float(fc), fwhm_s=float(cfg["fwhm_s"]), delay_s=cfg.get("delay_s"))


@dataclass(frozen=True)
class Impact(Excitation):
    """Particle 1 starts with ``velocity_m_per_s`` (> 0: toward the wall), the rest of the chain
    at rest, the actuator held at u0 = 0 (module docstring). The velocity sets the displacement
    scale v / omega_max of the response, so the velocities' absolute tolerance is atol v."""

    velocity_m_per_s: float
    kind: str = "impact"
    broadband: ClassVar[bool] = True
    actuated: ClassVar[bool] = False

    def __post_init__(self) -> None:
        _positive(self, "velocity_m_per_s")

    @property
    def end_s(self) -> float:
        return 0.0

    def max_frequency_hz(self) -> float:
        """0: the actuator stays at rest (the initial velocity reaches every mode: ``broadband``)."""
        return 0.0

    @property
    def initial_velocity_m_per_s(self) -> float:
        return float(self.velocity_m_per_s)

    def displacement_scale_m(self, omega_max_rad_s: float) -> float:
        """v / omega_max: the displacement of a motion of speed v at the chain's top frequency."""
        return float(self.velocity_m_per_s) / omega_max_rad_s

    def displacement(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.zeros_like(t)

    def compiled_params(self) -> tuple[float, float, float, float, float]:
        return (0.0, 0.0, 0.0, 0.0, 0.0)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], wsl_freqs: Mapping[str, float] | None = None,
                    where: str = "excitation") -> Impact:
        return cls(velocity_m_per_s=float(cfg["velocity_m_per_s"]))


def actuator_displacement(exc: Excitation, t: ArrayLike) -> NDArray[np.float64]:
    """u0(t) in m for the excitation ``exc`` (vectorised over t)."""
    if not isinstance(exc, Excitation):
        raise TypeError(f"unknown excitation {exc!r}; expected one of {sorted(EXCITATIONS)} (physics.excitation)")
    return exc.displacement(np.asarray(t, dtype=float))


def drive_max_frequency_hz(exc: Excitation) -> float:
    """Highest frequency the actuator puts in (``Excitation.max_frequency_hz``): the chirp's end
    (or start) frequency, the pulse centre plus 3/FWHM, 0 for an impact (the actuator stays at
    rest). Sets the accuracy step of the stiffness test and the grouping of lock-step batches."""
    if not isinstance(exc, Excitation):
        raise TypeError(f"unknown excitation {exc!r}; expected one of {sorted(EXCITATIONS)} (physics.excitation)")
    return exc.max_frequency_hz()


def with_amplitude(exc: Excitation, amplitude_m: float) -> Excitation:
    """The same excitation with another displacement amplitude (a drive of the actuator)."""
    if not hasattr(exc, "amplitude_m"):
        raise ValueError(f"a {exc.kind} excitation has no displacement amplitude to set (got {exc!r})")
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
