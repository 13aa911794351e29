"""Physical parameters of the chain: material of the cylinders and the boundary springs."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping


@dataclass(frozen=True)
class Material:
    """Cylinder material and geometry (paper Sec. II; fused quartz by default). SI units."""

    density: float  # kg/m^3
    youngs_modulus: float  # Pa
    poisson_ratio: float  # 1
    radius: float  # m
    height: float  # m

    def __post_init__(self) -> None:
        for name in ("density", "youngs_modulus", "radius", "height"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"material.{name} must be a positive finite number, got {value!r}")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(
                f"material.poisson_ratio must lie in (-1, 0.5), got {self.poisson_ratio!r}"
            )

    @property
    def mass(self) -> float:
        """Mass of one cylinder, m = rho pi R^2 H (paper, after Eq. 4), in kg."""
        return self.density * math.pi * self.radius**2 * self.height

    @property
    def hertz_prefactor(self) -> float:
        """2E / (3 (1 - nu^2)), the prefactor of Eq. (2), in Pa."""
        return 2.0 * self.youngs_modulus / (3.0 * (1.0 - self.poisson_ratio**2))

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "Material":
        return cls(**{k: float(cfg[k]) for k in
                      ("density", "youngs_modulus", "poisson_ratio", "radius", "height")})


@dataclass(frozen=True)
class Boundary:
    """Linear end springs of Eqs. (6a)/(6b): actuator side k_a and wall (force sensor) k_e, N/m."""

    k_actuator: float
    k_wall: float

    def __post_init__(self) -> None:
        for name in ("k_actuator", "k_wall"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"boundary.{name}_N_per_m must be positive and finite, got {value!r}")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any]) -> "Boundary":
        return cls(k_actuator=float(cfg["k_actuator_N_per_m"]), k_wall=float(cfg["k_wall_N_per_m"]))
