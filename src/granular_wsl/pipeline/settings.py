"""Settings objects built from several config sections at once: the tolerance study's and a
scene's chain factory (``tolerance_settings`` converts nothing, so tables keep the values and
types the config holds). A study whose settings come from one section builds them itself,
``<Study>Settings.from_config`` (as ``Material.from_config``), so that a job's import closure holds
its own study only (``pipeline.closure``: an edit of one study reruns that study's jobs)."""
from __future__ import annotations

from typing import Any, Mapping

from ..physics.chain import ChainFactory
from ..physics.params import Boundary, Material
from ..studies.tolerance import ToleranceSettings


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
