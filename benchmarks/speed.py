"""Speed of the compiled DOP853 path against scipy's solve_ivp with a Python right-hand side.

Problem: the paper's chain (21 cylinders, F0 = 100 N, tau = 12.5 ms), a 5-30 kHz chirp over
10 ms whose amplitude makes the linearised chain transmit 0.55 N, sampled every 1 us.
Error: max |v - v_ref| / max |v_ref| against one reference for every method, the compiled path
at rtol = atol = 1e-13 (its own error is bounded by its difference to rtol = 1e-12, printed).
For each method the loosest tolerance on a half-decade grid that reaches 1e-6 is found.

Baselines, both with the Python right-hand side ``motion.make_rhs``:
- SciPy RK45 at its own loosest tolerance (what solve_ivp does by default);
- SciPy DOP853 at the compiled path's tolerance: the same tableau, error norm and step control,
  so the same steps (checked: steps and right-hand-side counts printed side by side); the ratio
  to it is what compilation alone buys, the rest of the RK45 ratio is the better algorithm.

Timing (CPU time of the calling thread, ``harness.thread_timed``, which a busy shared machine
distorts less than wall time; the host line of benchmarks/harness.py before and after): the compiled path is warmed first (its first call compiles or loads the kernel and
allocates the output arrays, which later calls reuse; the page faults per call are printed),
then ROUNDS (``--rounds``) interleaved rounds, each timing the compiled whole call CALLS times (median) and each
baseline once, so a change of load hits all of them alike. The whole call is timed as a user
makes it (``simulate()``, its output memory reused from the previous call, which was dropped)
and into the caller's arrays (``simulate(..., out=(u, v))``); the compiled kernel alone is its
CPU time inside the call (``Simulation.extra["kernel_cpu_s"]``). Printed per round and as
median [min-max] over the rounds; the speed-up on the last line is the median of the
per-round ratios of the whole call.

Also printed: a flop-count lower bound for DOP853 at the step count it takes (op counts times
the best throughput of each kind of operation measured on this machine), see README
"Numerics" section.

The compiled path runs the kernel specialised for the chain's length, as the pipeline's jobs do
(``integrate.dop853.specialise_kernels``); each round also times the generic kernel (the chain
length a run-time argument, the library's default for lengths not named), same steps, same numbers.

    python benchmarks/speed.py [--rounds 5]   # ~1 min on a quiet machine, several under load
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys

import numpy as np
import scipy.integrate
from harness import host_line, thread_timed
from paper import ROOT, paper_problem
from scipy.integrate import solve_ivp

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import dop853
from granular_wsl.integrate.base import DEFAULT_MAX_REL_ERROR
from granular_wsl.physics import motion

sys.path.insert(0, str(ROOT / "tools"))
import cost_model  # noqa: E402  (tools/cost_model.py: the flop-count lower bound)

TARGET = 1e-6
DURATION = 10e-3
RTOLS = [10 ** (-k / 2) for k in range(10, 23)]  # 1e-5 ... 1e-11
ROUNDS = 5
CALLS = 9  # compiled whole calls per round
WARM = 5


def scipy_python_rhs(method, chain, exc, model, t_grid, rtol):
    """(v, CPU s, steps, rhs) of solve_ivp(method) with the Python right-hand side."""
    n = chain.n_particles
    A, om = motion.velocity_scale(chain, exc)
    atol = np.r_[np.full(n, rtol * A), np.full(n, rtol * A * om)]
    rhs = motion.make_rhs(chain, exc, model)
    n_steps = 0

    class Counting(getattr(scipy.integrate, method)):  # counts accepted steps
        def step(self):
            nonlocal n_steps
            msg = super().step()
            n_steps += 1
            return msg

    sol, t = thread_timed(solve_ivp, rhs, (0.0, t_grid[-1]), np.zeros(2 * n), method=Counting, t_eval=t_grid,
                          rtol=rtol, atol=atol)
    cpu = t.cpu_s
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y[n:].T, cpu, n_steps, int(sol.nfev)


def fast_run(chain, exc, model, rtol, with_cpu=False, out=None, max_rel_error=None):
    """One whole simulate() call; ``max_rel_error=None``: the run alone (no error estimate), else
    the accuracy policy with its companion run(s) (``integrate.accuracy``)."""
    kw = {} if out is None else {"out": out}
    sim, t = thread_timed(integrate.simulate, chain, exc, model,
                          integrate.Solver("dop853-numba", rtol, rtol, max_rel_error=max_rel_error), DURATION, **kw)
    cpu = t.cpu_s
    return (sim, cpu) if with_cpu else sim


def minor_faults() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def span(xs, scale=1.0, fmt=".2f") -> str:
    return f"{statistics.median(xs) * scale:{fmt}} [{min(xs) * scale:{fmt}}-{max(xs) * scale:{fmt}}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=ROUNDS, help=f"interleaved timing rounds (default {ROUNDS})")
    n_rounds = ap.parse_args().rounds
    print(host_line())
    chain, exc, model = paper_problem(DURATION)
    dop853.specialise_kernels([chain.n_particles])
    fast_run(chain, exc, model, 1e-6)  # load/compile
    ref = fast_run(chain, exc, model, 1e-13)
    ref12 = fast_run(chain, exc, model, 1e-12)
    bound = errors.rel_velocity_error(ref12.v, ref.v)
    print(f"reference: dop853-numba rtol=atol=1e-13, {ref.n_steps} steps; |ref(1e-12) - ref(1e-13)| = {bound:.2e}")

    # loosest tolerance reaching the target, compiled path
    for r in RTOLS:
        s = fast_run(chain, exc, model, r)
        e = errors.rel_velocity_error(s.v, ref.v)
        print(f"  dop853-numba rtol={r:.1e}: error {e:.2e}, {s.n_steps} steps, {s.n_rhs} rhs")
        if e <= TARGET:
            r_fast, e_fast, sim_fast = r, e, s
            break

    # loosest tolerance reaching the target, scipy RK45 with the Python right-hand side
    for r in RTOLS[2:]:
        v, w, st, nfev = scipy_python_rhs("RK45", chain, exc, model, ref.t, r)
        e = errors.rel_velocity_error(v, ref.v)
        print(f"  scipy RK45    rtol={r:.1e}: error {e:.2e}, {st} steps, {nfev} rhs, {w:.2f} s")
        if e <= TARGET:
            r_rk, e_rk, st_rk, nfev_rk = r, e, st, nfev
            break
    # scipy DOP853 with the Python right-hand side at the compiled path's tolerance
    v, w, st_dp, nfev_dp = scipy_python_rhs("DOP853", chain, exc, model, ref.t, r_fast)
    e_dp = errors.rel_velocity_error(v, ref.v)
    same = "same steps as dop853-numba" if (st_dp, nfev_dp) == (sim_fast.n_steps, sim_fast.n_rhs) else \
        f"DIFFERENT steps from dop853-numba ({sim_fast.n_steps} steps, {sim_fast.n_rhs} rhs)"
    print(f"  scipy DOP853  rtol={r_fast:.1e}: error {e_dp:.2e}, {st_dp} steps, {nfev_dp} rhs, {w:.2f} s ({same})")

    # warm the compiled whole call: its first call allocates the output, later ones reuse it
    faults = []
    for _ in range(WARM):
        f0 = minor_faults()
        fast_run(chain, exc, model, r_fast)
        faults.append(minor_faults() - f0)
    print(f"page faults of the first {WARM} whole calls: {faults} (3.4 MB of output = 820 pages of 4 KiB)")
    # the caller's own output arrays (simulate(..., out=(u, v))): no output allocation in the call at all
    out = (np.empty_like(sim_fast.u), np.empty_like(sim_fast.v))
    rounds = []
    for k in range(n_rounds):
        rnd = {}
        whole, kernel, kernel_wall, flt = [], [], [], 0
        for _ in range(CALLS):
            f0 = minor_faults()
            sim, cpu = fast_run(chain, exc, model, r_fast, with_cpu=True)
            flt += minor_faults() - f0
            whole.append(cpu)
            kernel.append(sim.extra["kernel_cpu_s"])
            kernel_wall.append(sim.wall_time_s)
            del sim  # dropped: the next call may reuse its output memory
        rnd["fast"] = statistics.median(whole)
        rnd["kernel"] = statistics.median(kernel)
        rnd["kernel_wall"] = statistics.median(kernel_wall)
        rnd["faults"] = flt / CALLS
        whole = []
        for _ in range(CALLS):
            whole.append(fast_run(chain, exc, model, r_fast, with_cpu=True, out=out)[1])
        rnd["out"] = statistics.median(whole)
        dop853.specialise_kernels([])
        generic = [fast_run(chain, exc, model, r_fast) for _ in range(CALLS)]
        dop853.specialise_kernels([chain.n_particles])
        if any((g.n_steps, g.n_rhs) != (sim_fast.n_steps, sim_fast.n_rhs) or not np.array_equal(g.v, sim_fast.v)
               for g in generic):
            raise RuntimeError("the generic kernel's numbers differ from the specialised kernel's")
        rnd["generic"] = statistics.median(g.extra["kernel_cpu_s"] for g in generic)
        del generic
        policy = [fast_run(chain, exc, model, r_fast, with_cpu=True, max_rel_error=DEFAULT_MAX_REL_ERROR)
                  for _ in range(CALLS)]
        rnd["policy"] = statistics.median(cpu for _, cpu in policy)
        estimate = policy[-1][0].error_estimate
        del policy
        rnd["rk"] = scipy_python_rhs("RK45", chain, exc, model, ref.t, r_rk)[1]
        rnd["dp"] = scipy_python_rhs("DOP853", chain, exc, model, ref.t, r_fast)[1]
        cost_model.machine_throughput(refresh=True)  # the bound is a timing too: measured in every round
        rnd["bound"] = cost_model.dop853_lower_bound_s(sim_fast, chain.n_particles, 2 * chain.n_particles)["total_s"]
        rounds.append(rnd)
        print(f"  round {k + 1}: dop853-numba whole call {rnd['fast'] * 1e3:.2f} ms ({rnd['faults']:.0f} faults/call), "
              f"kernel {rnd['kernel'] * 1e3:.2f} ms (generic {rnd['generic'] * 1e3:.2f} ms), into out= {rnd['out'] * 1e3:.2f} ms, with the error estimate "
              f"{rnd['policy'] * 1e3:.2f} ms; RK45 {rnd['rk']:.3f} s, "
              f"DOP853-python {rnd['dp']:.3f} s -> {rnd['rk'] / rnd['fast']:.0f}x, {rnd['dp'] / rnd['fast']:.0f}x")
    lb = cost_model.dop853_lower_bound_s(sim_fast, chain.n_particles, n_record=2 * chain.n_particles)
    print("times are CPU time of the calling thread (harness.thread_timed; robust on a shared machine); "
          f"median [min-max] over {n_rounds} interleaved rounds; load average {os.getloadavg()[0]:.1f}")
    print(f"dop853-numba : rtol={r_fast:.1e} error {e_fast:.2e}  whole simulate() call "
          f"{span([r['fast'] for r in rounds], 1e3)} ms, compiled kernel alone {span([r['kernel'] for r in rounds], 1e3)} ms "
          f"(wall clock {span([r['kernel_wall'] for r in rounds], 1e3)} ms) ({sim_fast.n_steps} steps, {sim_fast.n_rhs} rhs)")
    print(f"dop853-numba : generic kernel (N an argument) {span([r['generic'] for r in rounds], 1e3)} ms, "
          f"generic/specialised {span([r['generic'] / r['kernel'] for r in rounds])} (per-round ratios)")
    print(f"dop853-numba : whole simulate() call into the caller's out=(u, v) arrays "
          f"{span([r['out'] for r in rounds], 1e3)} ms")
    print(f"dop853-numba : whole simulate() call with the default accuracy policy (max_rel_error = "
          f"{DEFAULT_MAX_REL_ERROR:g}: the run and its companion at rtol/10; estimate {estimate:.2e}) "
          f"{span([r['policy'] for r in rounds], 1e3)} ms")
    print(f"scipy DOP853 : rtol={r_fast:.1e} error {e_dp:.2e}  Python rhs, solve_ivp call "
          f"{span([r['dp'] for r in rounds], 1, '.3f')} s ({st_dp} steps, {nfev_dp} rhs)")
    print(f"scipy RK45   : rtol={r_rk:.1e} error {e_rk:.2e}  Python rhs, solve_ivp call "
          f"{span([r['rk'] for r in rounds], 1, '.3f')} s ({st_rk} steps, {nfev_rk} rhs)")
    kb = [r["kernel"] / r["bound"] for r in rounds]
    wb = [r["fast"] / r["bound"] for r in rounds]
    print(f"flop-count lower bound at {sim_fast.n_steps} steps: {span([r['bound'] for r in rounds], 1e3)} ms "
          f"(last round: rhs {lb['rhs_s'] * 1e3:.2f}, stages {lb['stages_s'] * 1e3:.2f}, dense {lb['dense_s'] * 1e3:.2f}); "
          f"kernel (CPU)/bound = {span(kb)}, whole call (CPU)/bound = {span(wb)} (max_rel_error = None: no "
          f"estimate), {span([r['policy'] / r['bound'] for r in rounds])} (default max_rel_error: with the "
          "companion run) (per-round ratios)")
    print(f"  machine throughput used: g {lb['g'] * 1e9:.2f} ns/force, fma {lb['fma'] * 1e9:.3f} ns, "
          f"u0 {lb['u0'] * 1e9:.1f} ns")
    print(host_line())
    dp_ratio = [r["dp"] / r["fast"] for r in rounds]
    print(f"speed-up vs scipy DOP853 (same steps, Python rhs): {span(dp_ratio, 1, '.0f')} (compilation alone)")
    out_ratio = [r["rk"] / r["out"] for r in rounds]
    print(f"speed-up vs scipy RK45 with out= arrays: {span(out_ratio, 1, '.0f')}")
    rk_ratio = [r["rk"] / r["fast"] for r in rounds]
    print(f"speed-up vs scipy RK45 at {TARGET:.0e} relative velocity error: {statistics.median(rk_ratio):.0f} "
          f"(rounds {min(rk_ratio):.0f}-{max(rk_ratio):.0f}; whole simulate() call)")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
