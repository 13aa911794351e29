"""The problem the verification studies (work-precision, stability) run on: a chain, its model
and a drive, taken from a scene of the config (``pipeline.scene.verification_problem``), so a
user asks for them on their own chain and material."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

from ..physics.chain import Chain, build_chain
from ..physics.contact import Eccentricity
from ..physics.excitation import Chirp, Excitation, with_amplitude
from ..physics.motion import Model, linear_wall_force_per_metre, wave_arrival_time_s
from ..physics.params import Boundary, Material


@dataclass(frozen=True)
class Problem:
    """A chain given by its contact angles (beta from Eq. 2), its model of Eq. (4) and a drive
    shape at unit amplitude, scaled either to ``displacement_m`` or so that the linearised
    chain transmits ``max_force_N`` to the wall (the paper's ~0.55 N, docs/paper_notes.md 11).
    ``record_s``: the length of the scene's own run, over which its ``shape`` sets the scene's own
    amplitude (:meth:`scene_amplitude_m`); ``scene``: its name, for labels."""

    name: str
    angles_deg: tuple[float, ...]
    material: Material
    precompression_N: float
    boundary: Boundary
    eccentricity: Eccentricity
    model: Model
    shape: Excitation  # unit amplitude
    max_force_N: float | None = None
    displacement_m: float | None = None
    record_s: float | None = None
    scene: str | None = None

    def __post_init__(self) -> None:
        if (self.max_force_N is None) == (self.displacement_m is None):
            raise ValueError("Problem: give exactly one of max_force_N and displacement_m")

    def chain_with(self, angles_deg: Sequence[float] | None = None, name: str | None = None) -> Chain:
        """The problem's chain, or the same material, F0 and boundary with other angles."""
        return build_chain(self.name if name is None else name,
                           list(self.angles_deg if angles_deg is None else angles_deg), self.material,
                           self.precompression_N, self.boundary, self.eccentricity)

    def scene_amplitude_m(self) -> float:
        """The displacement amplitude the scene itself runs at: ``displacement_m``, or the
        amplitude whose linear response over the scene's record (``record_s``) transmits
        ``max_force_N`` to the wall."""
        if self.displacement_m is not None:
            return float(self.displacement_m)
        if self.record_s is None:
            raise ValueError(f"Problem {self.name!r}: a force target needs the scene's record (record_s) to give "
                             "the scene's own amplitude")
        per_m = linear_wall_force_per_metre(self.chain_with(), self.shape, self.model, self.record_s)
        return float(self.max_force_N) / per_m

    def at(self, duration_s: float, sweep_s: float | None = None) -> tuple[Chain, Excitation, Model]:
        """(chain, drive, model) for a run of ``duration_s``: a chirp sweeps over ``sweep_s``
        (default the whole run); a pulse keeps its shape. A force target is met over the run's
        own window when the drive reaches the wall within it (``motion.wave_arrival_time_s``);
        in a window too short for that (a long chain, a short stiff case) the drive is the scene's
        own amplitude (:meth:`scene_amplitude_m`), which the scene reaches, not the unbounded one
        a force target would ask for. :meth:`amplitude_rule` says which."""
        chain = self.chain_with()
        shape, window = self._window(duration_s, sweep_s)
        if self.displacement_m is not None:
            return chain, with_amplitude(shape, self.displacement_m), self.model
        if window < wave_arrival_time_s(chain, shape):
            return chain, with_amplitude(shape, self.scene_amplitude_m()), self.model
        per_m = linear_wall_force_per_metre(chain, shape, self.model, window)
        return chain, with_amplitude(shape, float(self.max_force_N) / per_m), self.model

    def amplitude_rule(self, duration_s: float, sweep_s: float | None = None) -> str:
        """How :meth:`at` sets the drive of a run of ``duration_s``, for labels."""
        if self.displacement_m is not None:
            return f"{self.displacement_m:g} m"
        shape, window = self._window(duration_s, sweep_s)
        if window < wave_arrival_time_s(self.chain_with(), shape):
            return (f"the scene's own amplitude ({self.max_force_N:g} N at the wall over its {self.record_s:g} s): "
                    f"a {window:g} s window is too short for the wave to reach the wall")
        return f"{self.max_force_N:g} N at the wall over the run"

    def _window(self, duration_s: float, sweep_s: float | None) -> tuple[Excitation, float]:
        if isinstance(self.shape, Chirp):
            window = duration_s if sweep_s is None else sweep_s
            return replace(self.shape, sweep_s=window), window
        return self.shape, duration_s
