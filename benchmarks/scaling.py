"""Cost of the compiled path against simulated time T and chain length N (issue 3: linear in both).

N = 21, 210, 2100 (the paper's head {90,5,90,7.5,90,15} then alternating 90/40), T = 10 ms; and
T = 5, 10, 20 ms at N = 21. One thread, rtol = atol = 1e-8, velocities of all particles on the
1 us grid (the single-chain kernel, through ``integrate.simulate_batch`` with lanes = 1 so that the
output buffer can be allocated and touched once: on a VM whose memory the host backs lazily,
fresh memory costs seconds per 100 MB on first touch, which would swamp the N = 2100 run; that
cost is printed apart). Prints the whole call's CPU time and the kernel's time (best of 3),
steps, and kernel time per (step x particle).

    python benchmarks/scaling.py        # ~15 s
"""
from __future__ import annotations

import argparse

import numba
import numpy as np
from harness import host_line, thread_timed, timed
from paper import paper, paper_angles, paper_problem

from granular_wsl import integrate

N_MAX = 2100
DT = 1e-6


def run(n_contacts: int, T: float, buf: np.ndarray, reps: int = 3):
    # drive amplitude of the 21-particle chain for every N (the amplitude rule of paper_problem
    # needs a dense state-space response, far too costly at N = 2100)
    _, exc, model = paper_problem(T)
    chain = paper().chain_with(paper_angles(n_contacts))
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8, max_rel_error=None)
    n_t = int(round(T / DT)) + 1
    out = buf[: n_t * chain.n_particles].reshape(1, n_t, chain.n_particles)
    best, kernel, res = float("inf"), float("inf"), None
    for _ in range(reps):
        res, t = thread_timed(integrate.simulate_batch, [chain], [exc], model, solver, T, lanes=1, out=out)
        best = min(best, t.cpu_s)
        kernel = min(kernel, res.wall_time_s)
    return best, kernel, res


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    numba.set_num_threads(1)
    print(host_line())
    buf, t = timed(np.ones, (int(round(20e-3 / DT)) + 1) * N_MAX)  # the largest output, touched once
    print(f"first touch of the output buffer ({buf.nbytes / 1e6:.0f} MB): {t.wall_s:.2f} s")
    run(20, 1e-3, buf, 1)
    print("whole call: CPU of the calling thread incl. setup (eigenvalues for the atol scale);")
    print("kernel: the compiled integration alone (wall, one thread); both best of 3")
    print("N     T_ms  call_s    kernel_s  steps  kernel_ns_per_step_per_particle")
    rows = [(20, 10e-3), (209, 10e-3), (2099, 10e-3), (20, 5e-3), (20, 20e-3)]
    for nc, T in rows:
        cpu, kernel, res = run(nc, T, buf)
        n = nc + 1
        steps = int(res.n_steps[0])
        print(f"{n:<5d} {T * 1e3:<5.0f} {cpu:<9.4f} {kernel:<9.4f} {steps:<6d} {kernel / steps / n * 1e9:.1f}")
    print(host_line())


if __name__ == "__main__":
    main()
