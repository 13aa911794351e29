"""From a resolved scene (``pipeline.config.resolve_scene``) to the objects of the physics, integrate and
studies layers."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from ..integrate import Solver
from ..physics.chain import Chain, build_chain, chain_from_table
from ..physics.excitation import Excitation, with_amplitude
from ..physics.motion import (
    WEAK_DRIVE_OVERLAP_FRACTION,
    Model,
    check_reachable,
    linear_wall_force_per_metre,
    smallest_static_overlap,
    velocity_scale,
)
from ..physics.params import Boundary, Material
from ..studies.problem import Problem
from .io import read_csv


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
    """The scene's excitation (``Excitation.from_config``; a drive at unit displacement amplitude);
    'WSLn' centre frequencies are looked up in ``wsl_freqs`` (label -> Hz, from the chain's
    eigenmodes)."""
    return Excitation.from_config(scene["excitation"], wsl_freqs, where=f"scenes.{scene['scene']}.excitation")


def drive_amplitude(scene: Mapping[str, Any], chain: Chain, model: Model, shape: Excitation) -> dict[str, float]:
    """The displacement amplitude of the scene's drive, m, and how it was set: either
    ``amplitude.displacement_m`` or ``amplitude.max_force_N``, the target peak dynamic force on the
    wall sensor, reached in the linearised damped chain over the scene's record (the paper's
    ~0.55 N, docs/paper_notes.md 11). Raises ValueError, naming the key and the fix, when the wave
    cannot reach the wall within the record (``motion.check_reachable``) or when the amplitude
    exceeds WEAK_DRIVE_OVERLAP_FRACTION of the chain's smallest static overlap and the scene does not
    say ``excitation.strongly_nonlinear: true``. Returns amplitude_m, drive_overlap_ratio and, for
    a force target, target_max_force_N and linear_gain_N_per_m."""
    key = f"scenes.{scene['scene']}.excitation"
    info: dict[str, float] = {}
    if not shape.actuated:  # the kind's own keys set its strength: gate its displacement scale
        a = shape.displacement_scale_m(velocity_scale(chain, shape)[1])
        ratio = a / smallest_static_overlap(chain)
        if ratio > WEAK_DRIVE_OVERLAP_FRACTION and not scene["excitation"].get("strongly_nonlinear", False):
            raise ValueError(
                f"{key}: the {shape.kind} excitation's displacement scale {a:.3g} m (Excitation.displacement_scale_m) "
                f"is {ratio:.3g} of the smallest static overlap of chain {chain.name!r} ({smallest_static_overlap(chain):.3g} m, "
                f"F0 = {chain.precompression_N:g} N); above {WEAK_DRIVE_OVERLAP_FRACTION:g} the run leaves the weakly "
                f"nonlinear regime of Eq. (5). Fix: a weaker excitation, or set {key}.strongly_nonlinear: true if that "
                "regime is what the scene is for.")
        return {"amplitude_m": 0.0, "displacement_scale_m": a, "drive_overlap_ratio": ratio}
    amp = scene["excitation"]["amplitude"]
    if "displacement_m" in amp:
        a = float(amp["displacement_m"])
    else:
        check_reachable(chain, shape, float(scene["duration_s"]), key=f"{key}.amplitude.max_force_N")
        gain = linear_wall_force_per_metre(chain, shape, model, float(scene["duration_s"]))
        a = float(amp["max_force_N"]) / gain
        info.update(target_max_force_N=float(amp["max_force_N"]), linear_gain_N_per_m=gain)
    ratio = a / smallest_static_overlap(chain)
    if ratio > WEAK_DRIVE_OVERLAP_FRACTION and not scene["excitation"].get("strongly_nonlinear", False):
        how = (f"max_force_N = {info['target_max_force_N']:g} N over a linear gain of {info['linear_gain_N_per_m']:.3g} "
               "N/m" if info else "displacement_m")
        raise ValueError(
            f"{key}.amplitude: the drive amplitude {a:.3g} m (from {how}) is {ratio:.3g} of the smallest static overlap "
            f"of chain {chain.name!r} ({smallest_static_overlap(chain):.3g} m, F0 = {chain.precompression_N:g} N); above "
            f"{WEAK_DRIVE_OVERLAP_FRACTION:g} the drive leaves the weakly nonlinear regime of Eq. (5) (contacts open near 1, "
            f"and a force target set on the linear chain no longer holds). Fix: a smaller amplitude (displacement_m <= {WEAK_DRIVE_OVERLAP_FRACTION * smallest_static_overlap(chain):.3g} m), "
            f"or set {key}.strongly_nonlinear: true if that regime is what the scene is for.")
    info.update(amplitude_m=a, drive_overlap_ratio=ratio)
    return info


def excitation_for_scene(scene: Mapping[str, Any], chain: Chain, model: Model,
                         wsl_freqs: Mapping[str, float] | None = None) -> tuple[Excitation, dict[str, float]]:
    """Excitation with its amplitude set (:func:`drive_amplitude`, which refuses a drive that cannot
    reach the wall or that leaves the weakly nonlinear regime unasked) and what set it."""
    shape = excitation_shape(scene, wsl_freqs)
    info = drive_amplitude(scene, chain, model, shape)
    info["f_center_hz"] = float(getattr(shape, "f_center_hz", np.nan))
    return (with_amplitude(shape, info["amplitude_m"]) if shape.actuated else shape), info


def verification_problem(scene: Mapping[str, Any], chain_table: pd.DataFrame, eccentricity: str,
                         wsl_freqs: Mapping[str, float] | None = None) -> Problem:
    """The scene as the problem of the verification studies (``studies.problem.Problem``): its
    chain rebuilt from the table's angles with the scene's material, F0, boundary and the
    contact law's eccentricity model (beta from Eq. 2, not the table's rounded copy), its model
    and its drive at unit amplitude with the scene's amplitude rule and record (the drive the
    scene runs, used where a study's window is too short for a force target)."""
    amp = scene["excitation"]["amplitude"]
    return Problem(name=str(scene["chain"]), angles_deg=tuple(float(a) for a in chain_table["angle_deg"]),
                   material=Material.from_config(scene["material"]),
                   precompression_N=float(scene["precompression_N"]), boundary=Boundary.from_config(scene["boundary"]),
                   eccentricity=eccentricity, model=model_for_scene(scene), shape=excitation_shape(scene, wsl_freqs),
                   max_force_N=None if "max_force_N" not in amp else float(amp["max_force_N"]),
                   displacement_m=None if "displacement_m" not in amp else float(amp["displacement_m"]),
                   record_s=float(scene["duration_s"]), scene=str(scene["scene"]))


#: the material keys that, with the chain and F0, make a system the paper's (data_ref/model_parameters.csv)
PAPER_MATERIAL_KEYS = ("density", "youngs_modulus", "poisson_ratio", "radius", "height")


def paper_system_differences(angles_deg: Sequence[float] | None, material: Mapping[str, float],
                             precompression_N: float, parameters: pd.DataFrame,
                             paper_angles: pd.DataFrame, rel_tol: float = 1e-9) -> list[str]:
    """How a system differs from the paper's (empty: it is the paper's): its contact angles
    against ``data_ref/contact_angles.csv`` (None: a designed chain, not the paper's), its material
    and F0 against ``data_ref/model_parameters.csv`` (to ``rel_tol``: the same numbers as printed)."""
    printed = dict(zip(parameters["parameter"], parameters["value"].astype(float)))
    out: list[str] = []
    ref = paper_angles["angle_deg"].to_numpy(float)
    if angles_deg is None:
        out.append("its chain is a design, not the paper's chain")
    elif len(angles_deg) != ref.size or not np.allclose(angles_deg, ref, rtol=rel_tol, atol=0.0):
        out.append(f"its chain ({len(angles_deg) + 1} particles) is not the paper's ({ref.size + 1} particles, "
                   "data_ref/contact_angles.csv)")
    for key in PAPER_MATERIAL_KEYS:
        if not math.isclose(float(material[key]), printed[key], rel_tol=rel_tol):
            out.append(f"material.{key} = {float(material[key]):g}, the paper's is {printed[key]:g}")
    if not math.isclose(float(precompression_N), printed["precompression"], rel_tol=rel_tol):
        out.append(f"F0 = {float(precompression_N):g} N, the paper's is {printed['precompression']:g} N")
    return out


def paper_comparison(scene: Mapping[str, Any], angles_deg: Sequence[float] | None,
                     data_ref: str | Path = "data_ref") -> dict[str, Any]:
    """Whether the paper's numbers belong beside the scene's (``experiment_vs_simulation.csv``) and
    why: when the scene names ``paper_ref``, or when its chain (``angles_deg``; None for a design),
    material and F0 are the paper's (``data_ref/contact_angles.csv``, ``model_parameters.csv``).
    Returns {"applies": bool, "reason": str}."""
    name = scene["scene"]
    if scene.get("paper_ref"):
        return {"applies": True, "reason": f"scenes.{name}.paper_ref = {scene['paper_ref']}"}
    diff = paper_system_differences(angles_deg, scene["material"], float(scene["precompression_N"]),
                                    read_csv(Path(data_ref) / "model_parameters.csv"),
                                    read_csv(Path(data_ref) / "contact_angles.csv"))
    if not diff:
        return {"applies": True, "reason": "the paper's chain, material and F0 (data_ref/)"}
    return {"applies": False, "reason": f"not the paper's system ({'; '.join(diff)}): the paper's numbers do not "
                                        f"apply. Set scenes.{name}.paper_ref to compare anyway"}
