"""Batch path: M = 256 chains (a sweep over drive amplitude, the 40-degree contact angle and the
chirp's end frequency) advanced in one call of ``fast.simulate_batch`` on all cores.

Same problem as benchmarks/speed.py (10 ms chirp, 1 us sampling, velocities of all 21 particles
stored), default tolerance rtol = atol = 1e-8 (relative velocity error ~3e-7 < 1e-6, checked
here on the hardest chain against rtol = 1e-12). Prints per-chain wall time and per-chain CPU
time (all threads), for independent steps (lanes=1) and lock-step groups (lanes=16).

    python benchmarks/batch.py          # ~10 s, 430 MB of output arrays
"""
from __future__ import annotations

import time

import numba
import numpy as np

from granular_wsl import dynamics, fast, numerics
from granular_wsl.excitation import Chirp, with_amplitude

M = 256
DURATION = 10e-3


def sweep(M: int):
    base_chain, base_exc, model = numerics.paper_problem(DURATION)
    rng = np.random.default_rng(3)
    chains, excs = [], []
    for m in range(M):
        angles = numerics.paper_angles(20)
        a40 = 35.0 + 10.0 * rng.random()
        angles = [a40 if a == 40.0 else a for a in angles]
        chain, exc, _ = numerics.paper_problem(DURATION, angles_deg=angles)
        exc = Chirp(exc.amplitude_m * (0.5 + 1.5 * rng.random()), exc.f_start_hz,
                    25e3 + 10e3 * rng.random(), exc.sweep_s, exc.taper_s)
        chains.append(chain)
        excs.append(exc)
    return chains, excs, model


def main() -> None:
    chains, excs, model = sweep(M)
    solver = dynamics.Solver("dop853-numba", 1e-8, 1e-8)
    print(f"numba threads: {numba.get_num_threads()} (threading layer after first call below)")
    for lanes in (1, 16):
        fast.simulate_batch(chains[:2], excs[:2], model, solver, 1e-3, lanes=lanes)  # load/compile
        c0 = time.process_time()
        res = fast.simulate_batch(chains, excs, model, solver, DURATION, lanes=lanes)
        cpu = time.process_time() - c0
        worst = int(np.argmax(np.abs(res.v).max(axis=(1, 2))))
        ref = dynamics.simulate(chains[worst], excs[worst], model,
                                dynamics.Solver("dop853-numba", 1e-12, 1e-12), DURATION)
        err = numerics.rel_velocity_error(res.v[worst], ref.v)
        print(f"lanes={lanes:2d}: M={M}, wall {res.wall_time_s:.3f} s -> {res.wall_time_s / M * 1e3:.2f} ms per chain "
              f"(CPU {cpu / M * 1e3:.2f} ms per chain over {res.n_threads} threads); "
              f"steps {res.n_steps.min()}-{res.n_steps.max()}; error of the strongest-driven chain {err:.1e}")
        del res
    print(f"threading layer: {numba.threading_layer()}")
    print(f"per-chain wall time at M={M} (lanes=1): see above; target <= 2 ms")


if __name__ == "__main__":
    main()
