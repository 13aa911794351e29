"""From a resolved scene (``pipeline.config.resolve_scene``) to the objects of the physics, integrate and
studies layers."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import pandas as pd

from ..integrate import Solver
from ..physics.chain import Chain, build_chain, chain_from_table
from ..physics.excitation import Chirp, Excitation, GaussianPulse, with_amplitude
from ..physics.motion import Model, linear_wall_force_per_metre
from ..physics.params import Boundary, Material
from ..studies.problem import Problem


def chain_for_scene(scene: Mapping[str, Any], chain_table: pd.DataFrame) -> Chain:
    """The scene's chain from its table (angles, beta), with the scene's material, F0 and boundary.
    A scene whose material is not its chain's (``chain_material``, ``pipeline.resolve``) gets beta
    from Eq. (2) at its own material, not the table's."""
    mat = Material.from_config(scene["material"])
    if scene.get("chain_material", scene["material"]) != scene["material"]:
        return build_chain(scene["chain"], chain_table["angle_deg"].to_numpy(), mat, float(scene["precompression_N"]),
                           Boundary.from_config(scene["boundary"]), scene["eccentricity"])
    return chain_from_table(scene["chain"], chain_table["angle_deg"].to_numpy(),
                            chain_table["beta"].to_numpy(), mat.mass, float(scene["precompression_N"]),
                            Boundary.from_config(scene["boundary"]))


def model_for_scene(scene: Mapping[str, Any]) -> Model:
    m = scene["model"]
    return Model(contact=m["contact"], damping_tau_s=m["damping_tau_s"])


def solver_for_scene(scene: Mapping[str, Any]) -> Solver:
    return Solver.from_config(scene["solver"])


def excitation_shape(scene: Mapping[str, Any], wsl_freqs: Mapping[str, float] | None = None) -> Excitation:
    """The excitation at unit displacement amplitude; 'WSLn' centre frequencies are looked up
    in ``wsl_freqs`` (label -> Hz, from the chain's eigenmodes)."""
    e = scene["excitation"]
    if e["kind"] == "chirp":
        return Chirp(amplitude_m=1.0, f_start_hz=float(e["f_start_hz"]), f_end_hz=float(e["f_end_hz"]),
                     sweep_s=float(e["sweep_s"]), taper_s=float(e["taper_s"]))
    fc = e["f_center_hz"]
    if isinstance(fc, str):
        if not wsl_freqs or fc not in wsl_freqs:
            raise ValueError(f"scenes.{scene['scene']}.excitation.f_center_hz = {fc!r}: chain "
                             f"{scene['chain']!r} has no such WSL (found {sorted(wsl_freqs or {})}). "
                             "Fix: give the centre frequency in Hz.")
        fc = wsl_freqs[fc]
    return GaussianPulse(amplitude_m=1.0, f_center_hz=float(fc), fwhm_s=float(e["fwhm_s"]),
                         delay_s=e.get("delay_s"))


def excitation_for_scene(scene: Mapping[str, Any], chain: Chain, model: Model,
                         wsl_freqs: Mapping[str, float] | None = None) -> tuple[Excitation, dict[str, float]]:
    """Excitation with its amplitude set: either ``amplitude.displacement_m`` or
    ``amplitude.max_force_N``, the target peak dynamic force on the wall sensor, reached in
    the linearised damped chain (the paper's ~0.55 N, docs/paper_notes.md 11)."""
    shape = excitation_shape(scene, wsl_freqs)
    amp = scene["excitation"]["amplitude"]
    info: dict[str, float] = {}
    if "displacement_m" in amp:
        a = float(amp["displacement_m"])
    else:
        gain = linear_wall_force_per_metre(chain, shape, model, float(scene["duration_s"]))
        a = float(amp["max_force_N"]) / gain
        info["target_max_force_N"] = float(amp["max_force_N"])
    info["amplitude_m"] = a
    info["f_center_hz"] = float(getattr(shape, "f_center_hz", np.nan))
    return with_amplitude(shape, a), info


def verification_problem(scene: Mapping[str, Any], chain_table: pd.DataFrame, eccentricity: str,
                         wsl_freqs: Mapping[str, float] | None = None) -> Problem:
    """The scene as the problem of the verification studies (``studies.problem.Problem``): its
    chain rebuilt from the table's angles with the scene's material, F0, boundary and the
    contact law's eccentricity model (beta from Eq. 2, not the table's rounded copy), its model
    and its drive at unit amplitude with the scene's amplitude rule."""
    amp = scene["excitation"]["amplitude"]
    return Problem(name=str(scene["chain"]), angles_deg=tuple(float(a) for a in chain_table["angle_deg"]),
                   material=Material.from_config(scene["material"]),
                   precompression_N=float(scene["precompression_N"]), boundary=Boundary.from_config(scene["boundary"]),
                   eccentricity=eccentricity, model=model_for_scene(scene), shape=excitation_shape(scene, wsl_freqs),
                   max_force_N=None if "max_force_N" not in amp else float(amp["max_force_N"]),
                   displacement_m=None if "displacement_m" not in amp else float(amp["displacement_m"]))
