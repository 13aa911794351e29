"""Speed of the compiled DOP853 path against scipy's solve_ivp(RK45) with a Python right-hand side.

Problem: the paper's chain (21 cylinders, F0 = 100 N, tau = 12.5 ms), a 5-30 kHz chirp over
10 ms whose amplitude makes the linearised chain transmit 0.55 N, sampled every 1 us.
Error: max |v - v_ref| / max |v_ref| against the compiled path at rtol = atol = 1e-13 (its own
error is bounded by its difference to rtol = 1e-12, printed). For each method the loosest
tolerance on a half-decade grid that reaches 1e-6 is found, then both are timed side by side
(median CPU time of the calling thread over several runs, which a busy shared machine
distorts far less than wall time) and the ratio is printed on the last line.

Also printed: a flop-count lower bound for DOP853 at the step count it takes (op counts times
the best throughput of each kind of operation measured on this machine), see README
"Numerics" section.

    python benchmarks/speed.py            # ~30 s
"""
from __future__ import annotations

import statistics
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

from granular_wsl import dynamics, fast, numerics

TARGET = 1e-6
DURATION = 10e-3
RTOLS = [10 ** (-k / 2) for k in range(10, 23)]  # 1e-5 ... 1e-11


def rk45(chain, exc, model, t_grid, rtol):
    n = chain.n_particles
    A, om = dynamics.velocity_scale(chain, exc)
    atol = np.r_[np.full(n, rtol * A), np.full(n, rtol * A * om)]
    rhs = dynamics.make_rhs(chain, exc, model)
    c0 = time.thread_time()
    sol = solve_ivp(rhs, (0.0, t_grid[-1]), np.zeros(2 * n), method="RK45", t_eval=t_grid,
                    rtol=rtol, atol=atol)
    cpu = time.thread_time() - c0
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[n:].T, cpu, int(sol.nfev)


def fast_run(chain, exc, model, rtol, with_cpu=False):
    c0 = time.thread_time()
    sim = dynamics.simulate(chain, exc, model, dynamics.Solver("dop853-numba", rtol, rtol), DURATION)
    cpu = time.thread_time() - c0
    return (sim, cpu) if with_cpu else sim


def main() -> None:
    chain, exc, model = numerics.paper_problem(DURATION)
    fast_run(chain, exc, model, 1e-6)  # load/compile
    ref = fast_run(chain, exc, model, 1e-13)
    ref12 = fast_run(chain, exc, model, 1e-12)
    bound = numerics.rel_velocity_error(ref12.v, ref.v)
    print(f"reference: dop853-numba rtol=atol=1e-13, {ref.n_steps} steps; |ref(1e-12) - ref(1e-13)| = {bound:.2e}")

    # loosest tolerance reaching the target, compiled path
    for r in RTOLS:
        s = fast_run(chain, exc, model, r)
        e = numerics.rel_velocity_error(s.v, ref.v)
        print(f"  dop853-numba rtol={r:.1e}: error {e:.2e}, {s.n_steps} steps, {s.n_rhs} rhs")
        if e <= TARGET:
            r_fast, e_fast, sim_fast = r, e, s
            break
    kernel, whole = [], []
    for _ in range(21):
        sim, cpu = fast_run(chain, exc, model, r_fast, with_cpu=True)
        kernel.append(sim.wall_time_s)
        whole.append(cpu)
    t_kernel = statistics.median(kernel)
    t_fast = statistics.median(whole)

    # loosest tolerance reaching the target, scipy RK45 with the Python right-hand side
    for r in RTOLS[2:]:
        v, w, nfev = rk45(chain, exc, model, ref.t, r)
        e = numerics.rel_velocity_error(v, ref.v)
        print(f"  scipy RK45    rtol={r:.1e}: error {e:.2e}, {nfev} rhs, {w:.2f} s")
        if e <= TARGET:
            r_rk, e_rk = r, e
            break
    t_rk = statistics.median([w] + [rk45(chain, exc, model, ref.t, r_rk)[1] for _ in range(2)])

    lb = numerics.dop853_lower_bound_s(sim_fast, chain.n_particles, n_record=2 * chain.n_particles)
    print("times are CPU time of the calling thread (time.thread_time; robust on a shared machine), median")
    print(f"dop853-numba: rtol={r_fast:.1e} error {e_fast:.2e}  whole simulate() call {t_fast * 1e3:.2f} ms, "
          f"compiled kernel alone {t_kernel * 1e3:.2f} ms (wall) ({sim_fast.n_steps} steps, {sim_fast.n_rhs} rhs)")
    print(f"scipy RK45  : rtol={r_rk:.1e} error {e_rk:.2e}  solve_ivp call {t_rk:.3f} s")
    print(f"flop-count lower bound at {sim_fast.n_steps} steps: {lb['total_s'] * 1e3:.2f} ms "
          f"(rhs {lb['rhs_s'] * 1e3:.2f}, stages {lb['stages_s'] * 1e3:.2f}, dense {lb['dense_s'] * 1e3:.2f}); "
          f"kernel/bound = {t_kernel / lb['total_s']:.2f}, whole call/bound = {t_fast / lb['total_s']:.2f}")
    print(f"  machine throughput used: g {lb['g'] * 1e9:.2f} ns/force, fma {lb['fma'] * 1e9:.3f} ns, "
          f"u0 {lb['u0'] * 1e9:.1f} ns")
    print(f"speed-up vs scipy RK45 at {TARGET:.0e} relative velocity error: {t_rk / t_fast:.0f}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
