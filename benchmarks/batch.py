"""Batch path: M = 256 chains (a sweep over drive amplitude, the 40-degree contact angle and the
chirp's end frequency) advanced in one call of ``fast.simulate_batch`` on all cores.

Same problem as benchmarks/speed.py (10 ms chirp, 1 us sampling, velocities of all 21 particles
stored), default tolerance rtol = atol = 1e-8 (relative velocity error ~3e-7 < 1e-6, checked
here on the hardest chain against rtol = 1e-12). Prints per-chain wall time and per-chain CPU
time (all threads), for lock-step groups (lanes=16, the default) and independent steps
(lanes=1), each run 3 times; the last line is the median per-chain wall time of lanes=16.

    python benchmarks/batch.py          # ~20 s, 430 MB of output arrays
"""
from __future__ import annotations

import statistics
import time

import numba
import numpy as np

from granular_wsl import dynamics, fast, numerics
from granular_wsl.excitation import Chirp, with_amplitude

M = 256
DURATION = 10e-3
REPEATS = 3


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


def first_touch_s(nbytes: int) -> float:
    """Seconds to allocate and write ``nbytes`` of fresh memory (page faults only)."""
    start = time.perf_counter()
    a = np.empty(nbytes // 8)
    a[:] = 1.0
    elapsed = time.perf_counter() - start
    del a
    return elapsed


def main() -> None:
    chains, excs, model = sweep(M)
    solver = dynamics.Solver("dop853-numba", 1e-8, 1e-8)
    n_t = int(round(DURATION / solver.dt_sample_s)) + 1
    out_bytes = M * n_t * chains[0].n_particles * 8
    # On a VM whose memory the host backs lazily, the first touch of never-used guest memory
    # costs seconds (page faults served by the host), later ones ~0.1 s: measure it apart, then
    # time the integrator on memory the machine has touched before (as any long-running host).
    print(f"first touch of {out_bytes / 1e6:.0f} MB (output size): {first_touch_s(out_bytes):.3f} s; "
          f"again: {first_touch_s(out_bytes):.3f} s")
    print(f"numba threads: {numba.get_num_threads()}")
    medians = {}
    for lanes in (16, 1):
        fast.simulate_batch(chains[:2], excs[:2], model, solver, 1e-3, lanes=lanes)  # load/compile
        walls = []
        for rep in range(REPEATS):
            res = None  # free the previous output first, so every run reuses the same memory
            c0 = time.process_time()
            res = fast.simulate_batch(chains, excs, model, solver, DURATION, lanes=lanes)
            cpu = time.process_time() - c0
            walls.append(res.wall_time_s)
            print(f"  lanes={lanes:2d}: wall {res.wall_time_s:.3f} s -> {res.wall_time_s / M * 1e3:.2f} ms per chain "
                  f"(CPU {cpu / M * 1e3:.2f} ms per chain over {res.n_threads} threads); "
                  f"steps {res.n_steps.min()}-{res.n_steps.max()}")
        worst = int(np.argmax(np.abs(res.v).max(axis=(1, 2))))
        ref = dynamics.simulate(chains[worst], excs[worst], model,
                                dynamics.Solver("dop853-numba", 1e-12, 1e-12), DURATION)
        err = numerics.rel_velocity_error(res.v[worst], ref.v)
        medians[lanes] = statistics.median(walls) / M
        print(f"lanes={lanes:2d}: median {medians[lanes] * 1e3:.2f} ms per chain; error of the strongest-driven "
              f"chain {err:.1e} (against rtol 1e-12)")
        del res
    print(f"threading layer: {numba.threading_layer()}")
    print(f"per-chain wall time at M={M}, all {chains[0].n_particles} velocities stored (lanes=16, default), "
          f"median of {REPEATS}: {medians[16] * 1e3:.2f} ms (target <= 2 ms)")


if __name__ == "__main__":
    main()
