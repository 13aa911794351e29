"""The problem the verification studies (work-precision, stability) run on: a chain, its model
and a drive, taken from a scene of the config (``pipeline.scene.verification_problem``), so a
user asks for them on their own chain and material."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

from ..physics.chain import Chain, build_chain
from ..physics.contact import Eccentricity
from ..physics.excitation import Chirp, Excitation, with_amplitude
from ..physics.motion import Model, linear_wall_force_per_metre
from ..physics.params import Boundary, Material


@dataclass(frozen=True)
class Problem:
    """A chain given by its contact angles (beta from Eq. 2), its model of Eq. (4) and a drive
    shape at unit amplitude, scaled either to ``displacement_m`` or so that the linearised
    chain transmits ``max_force_N`` to the wall (the paper's ~0.55 N, docs/paper_notes.md 11)."""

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

    def __post_init__(self) -> None:
        if (self.max_force_N is None) == (self.displacement_m is None):
            raise ValueError("Problem: give exactly one of max_force_N and displacement_m")

    def chain_with(self, angles_deg: Sequence[float] | None = None, name: str | None = None) -> Chain:
        """The problem's chain, or the same material, F0 and boundary with other angles."""
        return build_chain(self.name if name is None else name,
                           list(self.angles_deg if angles_deg is None else angles_deg), self.material,
                           self.precompression_N, self.boundary, self.eccentricity)

    def at(self, duration_s: float, sweep_s: float | None = None) -> tuple[Chain, Excitation, Model]:
        """(chain, drive, model) for a run of ``duration_s``: a chirp sweeps over ``sweep_s``
        (default the whole run), its amplitude set over the sweep; a pulse keeps its shape."""
        chain = self.chain_with()
        shape = self.shape
        window = duration_s
        if isinstance(shape, Chirp):
            window = duration_s if sweep_s is None else sweep_s
            shape = replace(shape, sweep_s=window)
        if self.displacement_m is not None:
            return chain, with_amplitude(shape, self.displacement_m), self.model
        per_m = linear_wall_force_per_metre(chain, shape, self.model, window)
        return chain, with_amplitude(shape, float(self.max_force_N) / per_m), self.model
