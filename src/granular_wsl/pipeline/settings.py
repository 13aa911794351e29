"""The studies' settings objects built from the config, one function per study: each takes the
config sections its rule passes and converts the numbers its study takes as float or int
(``tolerance_settings`` and ``robust_design_settings`` convert nothing, so tables keep the values
and types the config holds)."""
from __future__ import annotations

from typing import Any, Mapping

from ..analysis.wsl import WSLCriteria
from ..physics.chain import ChainFactory
from ..physics.params import Boundary, Material
from ..studies.claims import ClaimsSettings
from ..studies.design import BlochSettings
from ..studies.experiment import NoiseSweepSettings
from ..studies.robust_design import RobustDesignSettings, RobustScreen
from ..studies.stability import StabilitySettings
from ..studies.tolerance import ToleranceSettings
from ..studies.work_precision import WorkPrecisionSettings


def tolerance_settings(monte_carlo: Mapping[str, Any], budget: Mapping[str, Any]) -> ToleranceSettings:
    """``sensitivity.monte_carlo`` and ``sensitivity.budget`` as one :class:`ToleranceSettings`."""
    return ToleranceSettings(sigmas_deg=tuple(monte_carlo["sigmas_deg"]), mc_samples=monte_carlo["samples"],
                             mc_seed=monte_carlo["seed"], agree_rel=monte_carlo["agree_rel"],
                             max_tolerance_deg=budget["max_tolerance_deg"], allocation=budget["allocation"],
                             check_samples=budget["check_samples"], check_seed=budget["seed"])


def scene_chain_factory(scene: Mapping[str, Any], precompression_N: float, eccentricity: str) -> ChainFactory:
    """The scene's material and boundary with the chain's F0 and the contact law's eccentricity."""
    return ChainFactory(Material.from_config(scene["material"]), precompression_N,
                        Boundary.from_config(scene["boundary"]), eccentricity)  # type: ignore[arg-type]


def work_precision_settings(wp: Mapping[str, Any]) -> WorkPrecisionSettings:
    """``numerics.work_precision`` as one :class:`WorkPrecisionSettings` (scalars as float or int,
    the tolerance lists in the config's order; ``dt_sample_s`` keeps its default)."""
    long_s = wp.get("long_duration_s")
    return WorkPrecisionSettings(duration_s=float(wp["duration_s"]), scipy_rtols=dict(wp["scipy_rtols"]),
                                 fast_rtols=tuple(wp["fast_rtols"]), symplectic_dts=dict(wp["symplectic_dt_s"]),
                                 reference_rtol=float(wp["reference_rtol"]), repeats=int(wp["repeats"]),
                                 target_error=float(wp["target_error"]),
                                 long_duration_s=None if long_s is None else float(long_s),
                                 stiff_rtols=tuple(float(r) for r in wp.get("stiff_rtols", [])))


def stability_settings(stability: Mapping[str, Any]) -> StabilitySettings:
    """``numerics.stability`` (but its ``scene``) as one :class:`StabilitySettings`, each number as
    float; a key the mapping lacks keeps the study's default."""
    return StabilitySettings(**{k: float(v) for k, v in stability.items() if k != "scene"})


def robust_design_settings(robust: Mapping[str, Any]) -> RobustDesignSettings:
    """``sensitivity.robust_design`` (but ``families`` and ``period_weight``, which pick the designs
    and weigh their claim) as one :class:`RobustDesignSettings`."""
    return RobustDesignSettings(resolutions_deg=tuple(robust["resolutions_deg"]), samples=robust["samples"],
                                seed=robust["seed"],
                                screen=RobustScreen(robust["screen_top_k"], robust["screen_samples"],
                                                    robust["screen_seed"]),
                                bootstrap=robust["bootstrap"], refine=robust.get("refine"))


def bloch_settings(bloch: Mapping[str, Any]) -> BlochSettings:
    """A scene's ``bloch`` block as one :class:`BlochSettings` (numbers as float)."""
    return BlochSettings(fraction=float(bloch["fraction"]), f_min_hz=float(bloch["f_min_hz"]),
                         f_max_hz=float(bloch["f_max_hz"]),
                         other_fractions=tuple(float(x) for x in bloch["other_fractions"]))


def noise_sweep_settings(sweep: Mapping[str, Any]) -> NoiseSweepSettings:
    """``experiment.noise_sweep`` (but its ``scene``) as one :class:`NoiseSweepSettings`; the
    peak-matching distance keeps the study's default."""
    return NoiseSweepSettings(snr_db=tuple(sweep["snr_db"]), seeds=int(sweep["seeds"]),
                              freq_tol_bins=float(sweep["freq_tol_bins"]))


def claims_settings(claims: Mapping[str, Any], damping_tau_s: float, wsl: Mapping[str, Any]) -> ClaimsSettings:
    """Config ``claims``, the pipeline's ``damping_tau_s`` and the chain's ``wsl`` criteria as one
    :class:`ClaimsSettings` (numbers as float)."""
    return ClaimsSettings(damping_tau_s=float(damping_tau_s), consistent_rel_tol=float(claims["consistent_rel_tol"]),
                          gravity_m_per_s2=float(claims["gravity_m_per_s2"]),
                          q_frequency_hz=float(claims["q_frequency_hz"]), criteria=WSLCriteria(**wsl))
