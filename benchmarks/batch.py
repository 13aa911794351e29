"""Batch path: M = 256 chains (a sweep over drive amplitude, the 40-degree contact angle and the
chirp's end frequency) advanced in one call of ``integrate.simulate_batch``.

Same problem as benchmarks/speed.py (10 ms chirp, 1 us sampling, velocities of all 21 particles
stored), default tolerance rtol = atol = 1e-8 (relative velocity error ~3e-7 < 1e-6, checked
here on the strongest-driven chain against rtol = 1e-12). Every run times the WHOLE call
(packing the chains' parameters and fresh output memory included) and prints, per chain, its
wall time, the compiled kernel's wall time and the process CPU time (all threads), and the
effective parallelism CPU / wall (about the thread count when every thread had a core of its
own; about 1 when other work held the other core). Configurations: lock-step groups (lanes=16,
the default) on all numba threads and on one thread, the latter also into one ``out=`` buffer
reused by every round (as a sweep of many batches; the single-chain loop reuses its output memory
by default), and independent steps (lanes=1) on all threads, and the single-chain path (one ``integrate.simulate`` call per chain, one thread), in
REPEATS interleaved rounds (benchmarks/harness.py: forward in odd rounds, reversed in even ones;
the host line before and after); medians [min-max] are printed, and each configuration's ratio to
the single-chain loop of the same round. The per-chain CPU time
is the figure a rerun on a busy shared machine reproduces best; the wall time follows how many
cores were free. The last line is the median whole-call wall time per chain of lanes=16.

    python benchmarks/batch.py [--chains 256] [--rounds 3]   # ~1 min, 430 MB of output arrays per call
"""
from __future__ import annotations

import argparse
import os
import statistics

import numba
import numpy as np
from harness import host_line, timed
from paper import paper_angles, paper_problem

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import dop853
from granular_wsl.physics.excitation import Chirp

M = 256
DURATION = 10e-3
REPEATS = 3


def sweep(M: int):
    base_chain, base_exc, model = paper_problem(DURATION)
    rng = np.random.default_rng(3)
    chains, excs = [], []
    for m in range(M):
        angles = paper_angles(20)
        a40 = 35.0 + 10.0 * rng.random()
        angles = [a40 if a == 40.0 else a for a in angles]
        chain, exc, _ = paper_problem(DURATION, angles_deg=angles)
        exc = Chirp(exc.amplitude_m * (0.5 + 1.5 * rng.random()), exc.f_start_hz,
                    25e3 + 10e3 * rng.random(), exc.sweep_s, exc.taper_s)
        chains.append(chain)
        excs.append(exc)
    return chains, excs, model


def first_touch_s(nbytes: int) -> float:
    """Seconds to allocate and write ``nbytes`` of fresh memory (page faults only)."""
    def touch():
        a = np.empty(nbytes // 8)
        a[:] = 1.0

    return timed(touch)[1].wall_s


def label(case: tuple[int, int, bool]) -> str:
    lanes, nth, into = case
    return f"lanes={lanes:2d} threads={nth}" + (" into out=" if into else "")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--chains", type=int, default=M, help=f"M, chains of the sweep (default {M})")
    ap.add_argument("--rounds", type=int, default=REPEATS, help=f"interleaved rounds (default {REPEATS})")
    a = ap.parse_args()
    M_, rounds = a.chains, a.rounds
    print(host_line())
    chains, excs, model = sweep(M_)
    dop853.specialise_kernels([chains[0].n_particles])  # as the pipeline's jobs (speed.py times the generic one)
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8, max_rel_error=None)
    n_t = int(round(DURATION / solver.dt_sample_s)) + 1
    out_bytes = M_ * n_t * chains[0].n_particles * 8
    # On a VM whose memory the host backs lazily, the first touch of never-used guest memory
    # costs seconds (page faults served by the host), later ones ~0.1 s: measure it apart, then
    # time the integrator on memory the machine has touched before (as any long-running host).
    print(f"first touch of {out_bytes / 1e6:.0f} MB (output size): {first_touch_s(out_bytes):.3f} s; "
          f"again: {first_touch_s(out_bytes):.3f} s")
    threads = numba.get_num_threads()
    print(f"numba threads: {threads}; load average {os.getloadavg()[0]:.1f} "
          f"(on a shared machine other work takes cores: see the effective parallelism)")
    # (lanes, threads, into): into = the velocities into one out= buffer reused by every round (a
    # sweep of many batches; the loop of simulate() reuses its output memory by default)
    configs = ([(16, threads, False), (16, 1, False), (16, 1, True), (1, threads, False)] if threads > 1
               else [(16, 1, False), (16, 1, True), (1, 1, False)])
    buffer = np.empty((M_, n_t, chains[0].n_particles))
    buffer[:] = 0.0  # touched once, before the rounds
    for lanes in (16, 1):
        integrate.simulate_batch(chains[:2], excs[:2], model, solver, 1e-3, lanes=lanes)  # load/compile
    runs = {c: [] for c in configs}
    loop = []  # the same M chains, one integrate.simulate call each (the single-chain path), one thread
    integrate.simulate(chains[0], excs[0], model, solver, 1e-3)  # load
    res = None

    def loop_of_simulate():
        for chain, exc in zip(chains, excs):
            integrate.simulate(chain, exc, model, solver, DURATION)

    for rep in range(rounds):
        for case in ([None, *configs] if rep % 2 == 0 else [*configs[::-1], None]):
            if case is None:
                numba.set_num_threads(1)
                _, t = timed(loop_of_simulate)
                loop.append((t.wall_s / M_, t.cpu_s / M_))
                print(f"  round {rep + 1} loop of simulate(), one thread: {t.wall_s / M_ * 1e3:.2f} ms per chain, "
                      f"CPU {t.cpu_s / M_ * 1e3:.2f} ms per chain")
                continue
            lanes, nth, into = case
            numba.set_num_threads(nth)
            res = None  # free the previous output first, so every run reuses the same memory
            res, t = timed(integrate.simulate_batch, chains, excs, model, solver, DURATION, lanes=lanes,
                           out=buffer if into else None)
            wall, cpu = t.wall_s, t.cpu_s
            runs[case].append((wall / M_, res.wall_time_s / M_, cpu / M_))
            print(f"  round {rep + 1} {label(case)}: whole call {wall / M_ * 1e3:.2f} ms per chain "
                  f"(kernel {res.wall_time_s / M_ * 1e3:.2f}), CPU {cpu / M_ * 1e3:.2f} ms per chain, "
                  f"parallelism {cpu / wall:.2f}; steps {res.n_steps.min()}-{res.n_steps.max()}")
            if rep == rounds - 1 and nth == threads and not into:
                worst = int(np.argmax(np.abs(res.v).max(axis=(1, 2))))
                ref = integrate.simulate(chains[worst], excs[worst], model,
                                        integrate.Solver("dop853-numba", 1e-12, 1e-12, max_rel_error=None), DURATION)
                err = errors.rel_velocity_error(res.v[worst], ref.v)
                print(f"  lanes={lanes:2d}: error of the strongest-driven chain {err:.1e} (against rtol 1e-12)")
    numba.set_num_threads(threads)
    del res

    def span(xs):
        return f"{statistics.median(xs) * 1e3:.2f} [{min(xs) * 1e3:.2f}-{max(xs) * 1e3:.2f}]"

    print(f"per chain, median [min-max] of {rounds} rounds (ms):")
    for case, r in runs.items():
        print(f"  {label(case)}: whole call wall {span([x[0] for x in r])}, kernel wall "
              f"{span([x[1] for x in r])}, CPU {span([x[2] for x in r])}, parallelism "
              f"{statistics.median(x[2] / x[0] for x in r):.2f}")
    print(f"  loop of simulate(), one thread: wall {span([x[0] for x in loop])}, CPU {span([x[1] for x in loop])}")
    # Absolute times on a shared VM follow the host (3-4x between hours here); the ratio to the
    # single-chain path timed in the same rounds is what a rerun reproduces.
    print("CPU per chain, loop of simulate() / batch, median [min-max] of the rounds' ratios:")
    for case, r in runs.items():
        ratios = [lp[1] / x[2] for lp, x in zip(loop, r)]
        walls = [lp[0] / x[0] for lp, x in zip(loop, r)]
        print(f"  {label(case)}: CPU {statistics.median(ratios):.2f}x "
              f"[{min(ratios):.2f}-{max(ratios):.2f}], wall {statistics.median(walls):.2f}x "
              f"[{min(walls):.2f}-{max(walls):.2f}]")
    print(f"threads: Python threads over the lock-step groups (the kernel releases the GIL); "
          f"load average {os.getloadavg()[0]:.1f}")
    head = runs[configs[0]]
    print(f"per-chain wall time at M={M_}, all {chains[0].n_particles} velocities stored (lanes=16, default, "
          f"{configs[0][1]} threads, whole call), median of {rounds}: {statistics.median(x[0] for x in head) * 1e3:.2f} ms "
          f"(CPU {statistics.median(x[2] for x in head) * 1e3:.2f} ms per chain; target <= 2 ms); "
          f"{statistics.median(lp[0] / x[0] for lp, x in zip(loop, head)):.2f}x the loop of simulate() in wall time")
    print(host_line())


if __name__ == "__main__":
    main()
