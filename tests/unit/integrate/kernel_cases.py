"""The runs of ``dop853-numba`` whose outputs ``data/dop853_reference.npz`` holds, as made by the
kernel before it was compiled per chain length and lane count (commit 265c707), and the
script that writes them:

    PYTHONPATH=<checkout of 265c707>/src python tests/unit/integrate/kernel_cases.py

Each case is one chain or a batch, with the paper's problem changed where the kernel takes
another path: the linear contact law, no damping, a drive strong enough for the exact Hertz
force, a weak F0 whose contacts open, a Gaussian pulse, and lock-step groups of 1 and 4 lanes
with chirps and pulses mixed. Stored per run: sha256 of u and v (every sample, bit for bit),
every 100th sample of both (to say by how much two runs differ), and the step counts.
"""
from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # tests/, for helpers.paper

from helpers.paper import paper_problem  # noqa: E402

from granular_wsl import integrate  # noqa: E402
from granular_wsl.physics.excitation import Chirp, GaussianPulse, with_amplitude  # noqa: E402
from granular_wsl.physics.motion import Model  # noqa: E402

REFERENCE = HERE / "data" / "dop853_reference.npz"
#: the kernel alone: the run as asked, no error estimate or refinement (``Solver.max_rel_error = None``;
#: 265c707's Solver, which wrote the reference, has no such field and ran no policy)
KERNEL_ONLY = {"max_rel_error": None} if "max_rel_error" in integrate.Solver.__dataclass_fields__ else {}
DURATION = 2e-3
SUBSAMPLE = 100


def single_cases():
    """name -> (chain, excitation, model, rtol) of the single-chain runs."""
    chain, exc, model = paper_problem(DURATION)
    return {
        "paper": (chain, exc, model, 1e-8),
        "paper_rtol1e-5": (chain, exc, model, 1e-5),
        "linear": (chain, exc, Model("linear", 12.5e-3), 1e-8),
        "undamped": (chain, exc, Model("hertz", None), 1e-9),
        "gmsp": (chain, GaussianPulse(3e-9, 18e3, 0.3e-3), model, 1e-9),
        "strong": (chain, with_amplitude(exc, 30 * exc.amplitude_m), model, 1e-8),
        "weak_F0": (chain.with_(precompression_N=1e-3), exc, model, 1e-8),
    }


def batch_problem():
    """Five chains of the batch cases: other 40-degree angles, amplitudes and end frequencies,
    the fourth driven by a Gaussian pulse."""
    chain, exc, model = paper_problem(DURATION)
    rng = np.random.default_rng(11)
    chains, excs = [], []
    for m in range(5):
        angles = [35.0 + 10.0 * rng.random() if a == 40.0 else a for a in chain.angles_deg]
        c = paper_problem(DURATION, angles_deg=angles)[0]
        amp = exc.amplitude_m * (0.5 + 1.5 * rng.random())
        if m == 3:
            excs.append(GaussianPulse(amp, 14e3 + 8e3 * rng.random(), 0.3e-3))
        else:
            excs.append(Chirp(amp, exc.f_start_hz, 25e3 + 10e3 * rng.random(), exc.sweep_s, exc.taper_s))
        chains.append(c)
    return chains, excs, model


def digest(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a, dtype=np.float64).tobytes()).hexdigest()


def runs():
    """name -> dict of the arrays stored for it (a batch stores v only)."""
    out = {}
    for name, (chain, exc, model, rtol) in single_cases().items():
        sim = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", rtol, rtol, **KERNEL_ONLY),
                                 DURATION)
        out[name] = {"u_sha": digest(sim.u), "v_sha": digest(sim.v), "u": sim.u[::SUBSAMPLE], "v": sim.v[::SUBSAMPLE],
                     "steps": np.array([sim.n_steps, sim.n_rhs, sim.extra["n_rejected"]])}
    chains, excs, model = batch_problem()
    for lanes in (1, 4):
        res = integrate.simulate_batch(chains, excs, model, integrate.Solver("dop853-numba", 1e-8, 1e-8, **KERNEL_ONLY),
                                       DURATION, lanes=lanes)
        out[f"batch_lanes{lanes}"] = {"v_sha": digest(res.v), "v": res.v[:, ::SUBSAMPLE],
                                      "steps": np.stack([res.n_steps, res.n_rhs, res.n_rejected])}
    return out


def flatten(results) -> dict[str, np.ndarray]:
    return {f"{name}/{key}": np.asarray(value) for name, fields in results.items() for key, value in fields.items()}


if __name__ == "__main__":
    REFERENCE.parent.mkdir(exist_ok=True)
    np.savez_compressed(REFERENCE, **flatten(runs()))
    print(f"wrote {REFERENCE}")
