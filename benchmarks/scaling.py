"""Cost of the compiled path against simulated time T and chain length N (issue 3: linear in both).

N = 21, 210, 2100 (the paper's head {90,5,90,7.5,90,15} then alternating 90/40), T = 10 ms; and
T = 5, 10, 20 ms at N = 21. Single thread, rtol = atol = 1e-8, velocities of all particles on the
1 us grid. Prints CPU time (thread time, best of 3), steps, and time per (step x particle).

    python benchmarks/scaling.py        # ~15 s
"""
from __future__ import annotations

import time

from granular_wsl import dynamics, numerics
from granular_wsl.chain import build_chain


def run(n_contacts: int, T: float, reps: int = 3):
    # drive amplitude of the 21-particle chain for every N (the amplitude rule of paper_problem
    # needs a dense state-space response, far too costly at N = 2100)
    _, exc, model = numerics.paper_problem(T)
    chain = build_chain("paper", numerics.paper_angles(n_contacts), numerics.PAPER_MATERIAL, 100.0,
                        numerics.PAPER_BOUNDARY)
    solver = dynamics.Solver("dop853-numba", 1e-8, 1e-8)
    best, sim = float("inf"), None
    for _ in range(reps):
        c0 = time.thread_time()
        sim = dynamics.simulate(chain, exc, model, solver, T)
        best = min(best, time.thread_time() - c0)
    return best, sim


def main() -> None:
    run(20, 1e-3, 1)
    print("N     T_ms  cpu_s     steps  ns_per_step_per_particle")
    rows = [(20, 10e-3), (209, 10e-3), (2099, 10e-3), (20, 5e-3), (20, 20e-3)]
    for nc, T in rows:
        cpu, sim = run(nc, T, reps=3 if nc < 2000 else 2)
        n = nc + 1
        print(f"{n:<5d} {T * 1e3:<5.0f} {cpu:<9.4f} {sim.n_steps:<6d} {cpu / sim.n_steps / n * 1e9:.1f}")


if __name__ == "__main__":
    main()
