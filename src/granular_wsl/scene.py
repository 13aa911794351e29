"""From a resolved scene (``config.resolve_scene``) to the objects of the physics modules."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import pandas as pd

from .chain import Chain, chain_from_table
from .dynamics import SYMPLECTIC_METHODS, Model, Simulation, Solver, linear_wall_force_per_metre, simulate
from .excitation import Chirp, Excitation, GaussianPulse, with_amplitude
from .params import Boundary, Material


def chain_for_scene(scene: Mapping[str, Any], chain_table: pd.DataFrame) -> Chain:
    """The scene's chain from its table (angles, beta), with the scene's F0 and boundary."""
    mat = Material.from_config(scene["material"])
    return chain_from_table(scene["chain"], chain_table["angle_deg"].to_numpy(),
                            chain_table["beta"].to_numpy(), mat.mass, float(scene["precompression_N"]),
                            Boundary.from_config(scene["boundary"]))


def model_for_scene(scene: Mapping[str, Any]) -> Model:
    m = scene["model"]
    return Model(contact=m["contact"], damping_tau_s=m["damping_tau_s"])


def full_model_scene(scene: Mapping[str, Any], damping_tau_s: float) -> dict[str, Any]:
    """The same scene with the full model of Eq. (4): Hertz contacts and damping."""
    out = dict(scene)
    out["model"] = {"contact": "hertz", "damping_tau_s": damping_tau_s}
    if scene["solver"]["method"] in SYMPLECTIC_METHODS:  # damped: the default compiled DOP853
        out["solver"] = {**scene["solver"], "method": "dop853-numba"}
    return out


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
    the linearised damped chain (the paper's ~0.55 N, PAPER_NOTES 11)."""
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


def contact_opening(chain: Chain, sim: Simulation) -> dict[str, Any]:
    """Smallest relative compression (delta + du)/delta over the run, per contact kind; a value
    <= 0 means a Hertz contact opened (the clamp [.]_+ of Eq. 4 was active)."""
    z = 1.0 + (sim.u[:, :-1] - sim.u[:, 1:]) / chain.delta
    za = 1.0 + (sim.u0 - sim.u[:, 0]) / chain.delta_actuator
    ze = 1.0 + sim.u[:, -1] / chain.delta_wall
    zmin = float(min(z.min(), za.min(), ze.min()))
    return {"min_relative_compression": zmin, "contacts_opened": int(zmin <= 0.0)}


def _integrate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float
               ) -> tuple[Simulation, str]:
    """(simulation, routing note). ``solver.method: auto`` picks the method by the stiffness test
    (``numerics.simulate_auto``: DOP853, or Radau IIA for stiff chains, refined where contacts
    open); an explicit method on a stiff chain is refused with the fix; fixed-step symplectic
    methods run as asked (their step is the user's choice)."""
    from . import numerics

    if solver.method == "auto":
        sim, _, reason = numerics.simulate_auto(chain, exc, model, solver, duration_s)
        return sim, f"auto: {reason}"
    if solver.method in SYMPLECTIC_METHODS:
        return simulate(chain, exc, model, solver, duration_s), "as requested (fixed step)"
    _, _, reason = numerics.choose_method(chain, model, exc, solver, duration_s, strict=True)
    return simulate(chain, exc, model, solver, duration_s), reason


def run_scene(scene: Mapping[str, Any], chain_table: pd.DataFrame,
              wsl_freqs: Mapping[str, float] | None = None) -> tuple[Simulation, dict[str, Any]]:
    """Simulate a scene; returns the simulation and the attributes to store with it."""
    chain = chain_for_scene(scene, chain_table)
    model = model_for_scene(scene)
    exc, info = excitation_for_scene(scene, chain, model, wsl_freqs)
    sim, info["routing"] = _integrate(chain, exc, model, solver_for_scene(scene), float(scene["duration_s"]))
    attrs: dict[str, Any] = {
        "scene": scene["scene"], "chain": scene["chain"], "excitation": dict(scene["excitation"]),
        "excitation_kind": scene["excitation"]["kind"], "model_contact": model.contact,
        "damping_tau_s": model.damping_tau_s, "precompression_N": chain.precompression_N,
        "k_actuator_N_per_m": chain.k_actuator, "k_wall_N_per_m": chain.k_wall,
        "n_particles": chain.n_particles, "dt_sample_s": float(scene["solver"]["dt_sample_s"]),
        "max_transmitted_force_N": float(np.max(np.abs(sim.f_wall))),
        **contact_opening(chain, sim),
        "atol_convention": "atol*A on u, atol*A*omega_max on v (A: drive amplitude)",
        **info,
    }
    return sim, attrs
