"""Compile the compiled integrators once, so that the jobs after it load numba's cache.

The compiled families are ``cache=True``: the first process that calls one compiles it (seconds
each) and writes the cache next to the sources; later processes load it (a fraction of a
second). Jobs started side by side in a fresh environment would each compile the same kernels.
The pipeline runs :func:`warm_up` once per group of :data:`KERNEL_GROUPS` before the jobs that
need the group: every job that integrates the explicit group, the verification studies also the
implicit one, a Monte Carlo in lock-step groups of L > 1 lanes also the batch one (at its L).
"""
from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable

import numpy as np

from ..physics.chain import Chain
from ..physics.excitation import Chirp, Excitation, GaussianPulse
from ..physics.motion import Model
from .base import Solver
from .dop853 import specialised_lengths
from .ivp import simulate, simulate_batch
from .methods import COMPILED_METHODS, FIXED_STEP_METHODS, METHODS

__all__ = ["BATCH_KERNEL", "KERNEL_GROUPS", "warm_up"]

#: the DOP853 kernel of ``simulate_batch``'s lock-step groups of L > 1 chains (with ``lanes=1``
#: it runs the single-chain kernel of ``dop853-numba``, compiled with the explicit group)
BATCH_KERNEL = "simulate_batch"
#: kernels by the jobs that need them: every integrating job the explicit and symplectic ones,
#: the verification studies also the implicit (stiff) one, lock-step batches of L lanes the batch
#: one (compiled for its L: a kernel per lane count)
KERNEL_GROUPS: dict[str, tuple[str, ...]] = {
    "explicit": tuple(n for n in COMPILED_METHODS if METHODS[n].kind != "implicit"),
    "batch": (BATCH_KERNEL,),
    "implicit": tuple(n for n in COMPILED_METHODS if METHODS[n].kind == "implicit"),
}


def warm_up(kernels: tuple[str, ...], chain: Chain, exc: Excitation, model: Model, duration_s: float,
            log: Callable[[str], None] | None = None, lanes: int = 16) -> list[dict[str, object]]:
    """Run each of ``kernels`` (names of compiled methods of ``integrate.METHODS``, or
    :data:`BATCH_KERNEL`, run as a lock-step group of ``lanes`` chains) once over ``duration_s``
    (a few hundred steps suffice); the DOP853 ones also on a chain of every length whose kernel is
    specialised (``dop853.specialise_kernels``: the chain's angles and stiffnesses repeated to that
    length). Returns one row per kernel: ``kernel`` and ``first_call_s`` (compile or cache load,
    plus the tiny runs)."""
    unknown = [k for k in kernels if k not in (*COMPILED_METHODS, BATCH_KERNEL)]
    if unknown:
        raise ValueError(f"warm_up: {unknown} are not compiled kernels; choose from "
                         f"{[*COMPILED_METHODS, BATCH_KERNEL]}")
    if int(lanes) < 2 and BATCH_KERNEL in kernels:
        raise ValueError(f"warm_up: lanes={lanes} for {BATCH_KERNEL!r}: a batch of 1 lane runs the single-chain kernel "
                         "of 'dop853-numba' (warm that one); give lanes >= 2")
    dt = min(duration_s / 20.0, 1e-6)
    if isinstance(exc, GaussianPulse) and exc.end_s > duration_s:  # a pulse must fit the record: any drive compiles
        exc = Chirp(exc.amplitude_m, sweep_s=duration_s, taper_s=0.0)
    lengths = specialised_lengths()
    chains = [chain] + ([] if lengths == "all" else
                        [chain.with_(angles_deg=np.resize(chain.angles_deg, n - 1), beta=np.resize(chain.beta, n - 1))
                         for n in sorted(lengths) if n != chain.n_particles])
    rows: list[dict[str, object]] = []
    for kernel in kernels:
        t0 = time.perf_counter()
        if kernel == BATCH_KERNEL:
            for c in chains:
                simulate_batch([c, c], [exc, exc], model, Solver("dop853-numba", dt_sample_s=dt, max_rel_error=None),
                               duration_s, lanes=int(lanes))
        elif kernel == "dop853-numba":
            for c in chains:
                simulate(c, exc, model, Solver(kernel, dt_sample_s=dt, max_rel_error=None), duration_s, allow_stiff=True)
        else:
            fixed = kernel in FIXED_STEP_METHODS  # the symplectic methods integrate the undamped chain only
            solver = Solver(kernel, fixed_step_s=dt / 4 if fixed else None, dt_sample_s=dt, max_rel_error=None)
            simulate(chain, exc, replace(model, damping_tau_s=None) if fixed else model, solver, duration_s,
                     allow_stiff=True)
        rows.append({"kernel": kernel, "first_call_s": time.perf_counter() - t0})
        if log is not None:
            log(f"{kernel}: first call {rows[-1]['first_call_s']:.2f} s")
    return rows
