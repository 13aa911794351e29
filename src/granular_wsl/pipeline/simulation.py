"""Simulating a scene: the nonlinear run of Eq. (4) through ``integrate.simulate`` and the
attributes stored with it."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import pandas as pd

from ..integrate import FIXED_STEP_METHODS, Simulation
from ..integrate.ivp import simulate
from ..physics.chain import Chain
from .scene import (
    chain_for_scene,
    excitation_for_scene,
    model_for_scene,
    solver_for_scene,
)


def full_model_scene(scene: Mapping[str, Any], damping_tau_s: float) -> dict[str, Any]:
    """The same scene with the full model of Eq. (4): Hertz contacts and damping."""
    out = dict(scene)
    out["model"] = {"contact": "hertz", "damping_tau_s": damping_tau_s}
    if scene["solver"]["method"] in FIXED_STEP_METHODS:  # damped: the default compiled DOP853
        out["solver"] = {**scene["solver"], "method": "dop853-numba"}
    return out


def contact_opening(chain: Chain, sim: Simulation) -> dict[str, Any]:
    """Smallest relative compression (delta + du)/delta over the run, per contact kind; a value
    <= 0 means a Hertz contact opened (the clamp [.]_+ of Eq. 4 was active)."""
    z = 1.0 + (sim.u[:, :-1] - sim.u[:, 1:]) / chain.delta
    za = 1.0 + (sim.u0 - sim.u[:, 0]) / chain.delta_actuator
    ze = 1.0 + sim.u[:, -1] / chain.delta_wall
    zmin = float(min(z.min(), za.min(), ze.min()))
    return {"min_relative_compression": zmin, "contacts_opened": int(zmin <= 0.0)}


def run_scene(scene: Mapping[str, Any], chain_table: pd.DataFrame,
              wsl_freqs: Mapping[str, float] | None = None) -> tuple[Simulation, dict[str, Any]]:
    """Simulate a scene; returns the simulation and the attributes to store with it."""
    chain = chain_for_scene(scene, chain_table)
    model = model_for_scene(scene)
    exc, info = excitation_for_scene(scene, chain, model, wsl_freqs)
    sim = simulate(chain, exc, model, solver_for_scene(scene), float(scene["duration_s"]))
    info["routing"] = sim.routing
    attrs: dict[str, Any] = {
        "scene": scene["scene"], "chain": scene["chain"], "excitation": dict(scene["excitation"]),
        "excitation_kind": scene["excitation"]["kind"], "model_contact": model.contact,
        "damping_tau_s": model.damping_tau_s, "precompression_N": chain.precompression_N,
        "k_actuator_N_per_m": chain.k_actuator, "k_wall_N_per_m": chain.k_wall,
        "n_particles": chain.n_particles, "dt_sample_s": float(scene["solver"]["dt_sample_s"]),
        "max_transmitted_force_N": float(np.max(np.abs(sim.f_wall))),
        **contact_opening(chain, sim),
        "atol_convention": "atol*A on u, atol*A*omega_max on v (A: drive amplitude)",
        **sim.accuracy(),  # error_estimate, error_method, max_rel_error, refinement, ... (integrate.accuracy)
        **info,
    }
    return sim, attrs

