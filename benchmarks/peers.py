"""Speed of the compiled DOP853 (``dop853-numba``) against the integrators a user would pick instead.

Problem: the one of benchmarks/speed.py (paper chain, 21 cylinders, 10 ms 5-30 kHz chirp whose
amplitude makes the linearised chain transmit 0.55 N, velocities of all particles on the 1 us
grid). Error: max |v - v_ref| / max |v_ref| on that grid against ONE reference for every
method, ``dop853-numba`` at rtol = atol = 1e-13 (its own error is bounded by its difference to
rtol = 1e-12, printed, and checked against an independent implementation, diffrax's Dopri8 at
1e-13, also printed). Tolerances follow ``integrate.Solver``: rtol = atol = tol, the absolute
tolerance being tol*A on displacements and tol*A*omega_max on velocities (diffrax, which takes
a scalar atol, integrates the state divided by those scales: the same error weights). Each
method runs at the loosest tolerance of a half-decade ladder (1e-5 ... 1e-12) reaching 1e-6.

Peers (each with the project's right-hand side, same formulas):
- diffrax (JAX, 64-bit): Dopri8 and Tsit5, jit-compiled (first call = compile + one run, printed
  apart), SaveAt on the grid; single chain; for M = 256 chains (those of benchmarks/batch.py)
  Dopri8 under ``jax.vmap`` (each chain its own steps) and the M chains stacked into one system
  (one step size, accepted when every chain's own error norm is below 1, as our lanes);
- SUNDIALS CVODE through scikit-sundae, BDF and Adams (dense linear solver for BDF's Newton
  iteration, finite-difference Jacobian); scikit-sundae takes a Python callable for the
  right-hand side (no C-function option), the fastest such callable is a numba-compiled
  function with the chain's parameters frozen in;
- SciPy ``solve_ivp`` DOP853 and LSODA and ``odeint`` (ODEPACK's LSODA driven from Fortran),
  each calling the same numba-compiled right-hand side; for M chains, ``odeint`` in a loop.
Ours: ``integrate.simulate(..., Solver("dop853-numba"))`` and ``integrate.simulate_batch`` (M = 256,
lanes = 16), timed as the whole call (per-chain setup and fresh output memory included).
Batch tolerances are chosen on 33 of the chains (every 8th and the strongest-driven) from each
method's single-chain tolerance down; the batch error is measured on those 33 chains.

Timing (benchmarks/harness.py): methods run in interleaved rounds (ours, then every peer; forward
in odd rounds, reversed in even ones), so a change of the load on a shared machine hits all of
them alike (runs over 20 s are timed once); the host line is printed before and after. Times are the
process CPU time (all threads: what the run costs), median [min-max] over the rounds, wall
time beside. Ours and the numba callables run on one thread; JAX/XLA keeps its default thread
pool (its CPU time over all threads is what is compared); the batch table also gives ours on
all numba threads. Ratio = median over the rounds of (method time / ours in the same round),
so > 1 means ours is faster; batch ratios are against ours on one thread. The last line is
``fastest peer / ours: single <r1>x, batch <r2>x`` (the smallest ratio of each table).
The table also goes to ``--out`` (CSV).

The peers live by family beside this driver: ``peers_jax`` (diffrax), ``peers_sundials`` (CVODE),
``peers_scipy`` (solve_ivp, odeint); ``peers_common`` holds the table row, the tolerance ladder
and the compiled right-hand side they share.

    pip install -e ".[bench]"
    python benchmarks/peers.py [--out results/benchmarks/peers.csv] [--rounds 5]   # ~10 min quiet, 20+ under load
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import statistics
import sys
from pathlib import Path

import numba as nb
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from batch import first_touch_s, sweep  # noqa: E402  (the chain family of benchmarks/batch.py)
from harness import host_line, interleaved, timed  # noqa: E402
from paper import paper_problem  # noqa: E402
from peers_common import DURATION, LADDER, N_ERR, TARGET, Method, choose_tol  # noqa: E402
from peers_jax import batch_methods, diffrax_methods  # noqa: E402
from peers_scipy import odeint_loop_method, scipy_methods  # noqa: E402
from peers_sundials import cvode_methods  # noqa: E402

from granular_wsl import integrate  # noqa: E402
from granular_wsl.analysis import errors  # noqa: E402
from granular_wsl.integrate import dop853  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks/peers.csv", help="CSV of the table")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved timing rounds (single chain)")
    ap.add_argument("--batch-rounds", type=int, default=3, help="interleaved timing rounds (batch)")
    ap.add_argument("--no-batch", action="store_true", help="skip the M = 256 comparison")
    ap.add_argument("--chains", type=int, default=256, help="M, chains in the batch comparison (default 256)")
    args = ap.parse_args()
    dop853.specialise_kernels([21])  # the paper chain's kernels, as the pipeline's jobs run them
    n_threads = nb.get_num_threads()
    print(host_line())
    print(f"machine: {os.cpu_count()} CPUs; numba threads available {n_threads}; "
          f"load average {os.getloadavg()[0]:.1f} (shared machine: times vary with the load)")

    chain, exc, model = paper_problem(DURATION)

    def ours_run(tol):
        sim = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", tol, tol, max_rel_error=None), DURATION)
        return sim.v, sim.n_steps, sim.n_rhs

    ours_run(1e-6)  # load/compile
    ref = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-13, 1e-13, max_rel_error=None),
                             DURATION)
    ref12 = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-12, 1e-12, max_rel_error=None),
                               DURATION)
    t_grid = ref.t
    bound = errors.rel_velocity_error(ref12.v, ref.v)

    def error_of(v):
        return errors.rel_velocity_error(np.asarray(v), ref.v)

    nb.set_num_threads(1)
    ours = Method("ours dop853-numba (whole simulate call)", ours_run)
    peers = []
    skipped = []
    dmeth, dfns, why = diffrax_methods(chain, exc, model, t_grid)
    peers += dmeth
    if why:
        skipped.append(why)
    cm, why = cvode_methods(chain, exc, model, t_grid)
    peers += cm
    if why:
        skipped.append(why)
    peers += scipy_methods(chain, exc, model, t_grid)

    print(f"reference: dop853-numba rtol=atol=1e-13, {ref.n_steps} steps; "
          f"|ref(1e-12) - ref(1e-13)| = {bound:.1e}")
    if dmeth:
        v13 = dmeth[0].run(1e-13)[0]
        print(f"  independent check: diffrax Dopri8 at tol 1e-13 differs from the reference by {error_of(v13):.1e}")
    print(f"loosest tolerance reaching {TARGET:.0e}:")
    for m in [ours] + peers:
        choose_tol(m, error_of)
    live = [m for m in peers if m.failed is None]
    print(f"timing: {args.rounds} interleaved rounds, one thread")
    rounds = interleaved({m.name: (lambda m=m: m.run(m.tol)) for m in [ours] + live}, args.rounds, warmup=False)
    for m in [ours] + live:
        for t in rounds.times[m.name]:
            m.add(t)
    del rounds

    rows = [ours] + peers
    batch_rows = []
    if not args.no_batch:
        single = {"ours": ours.tol, "scipy odeint LSODA": next(m.tol for m in peers if m.name.startswith("scipy odeint"))}
        single.update({m.name.replace(" (jit)", ""): m.tol for m in dmeth})
        batch_rows = run_batch(model, dfns, args.chains, args.batch_rounds, n_threads, single)

    header = (f"{'method':46s} {'tol':>7s} {'error':>8s} {'steps':>7s} {'rhs':>8s} {'CPU ms':>10s} "
              f"{'CPU range':>17s} {'wall ms':>9s} {'ratio':>7s}")
    print("\nsingle chain (one thread; ratio = time / ours, > 1: ours faster)")
    print(header)
    table = []
    for m in rows:
        table.append(report_row(m, ours, "single", 1))
    paired = {r["method"]: r["ratio"] for r in table if r["ratio"] != ""}
    best_single = min((paired[m.name], m.name) for m in live) if live else (math.nan, "none")
    for m in peers:
        if m.compile_s is not None:
            print(f"  {m.name}: first call (jit compile and one run) {m.compile_s:.2f} s, not in the times above")
    r2 = math.nan
    if batch_rows:
        ob1 = next(m for m in batch_rows if m.name.startswith("ours") and m.threads == 1)
        print(f"\nbatch, M = {args.chains} chains (times per batch; ratio = time / ours on one thread)")
        print(header)
        for m in batch_rows:
            table.append(report_row(m, ob1, "batch", m.threads))
        for m in batch_rows:
            if m.compile_s is not None:
                print(f"  {m.name}: first call (jit compile and one run) {m.compile_s:.2f} s, not in the times above")
        bp = [m for m in batch_rows if not m.name.startswith("ours") and m.failed is None]
        if bp:
            pb = {r["method"]: r["ratio"] for r in table if r["group"] == "batch" and r["ratio"] != ""}
            best_batch = min((pb[m.name], m.name) for m in bp)
            r2 = best_batch[0]
            print(f"fastest batch peer: {best_batch[1]}")
    for s in skipped:
        print(f"not measured: {s}")
    print(f"fastest single peer: {best_single[1]}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    print(f"table written to {out}")
    print(host_line())
    print(f"fastest peer / ours: single {best_single[0]:.1f}x, batch {r2:.1f}x")
    sys.stdout.flush()

def report_row(m, ours, group, threads):
    """Print and return one table row; ratio = median over the rounds of (time / ours' time in
    the same round), the paired ratio of the interleaved measurement."""
    if m.failed is not None or not m.cpu:
        print(f"{m.name:46s} failed: {m.failed}")
        return dict(group=group, method=m.name, threads=threads, tol="", error="", steps="", rhs="", cpu_s="",
                    cpu_min_s="", cpu_max_s="", wall_s="", ratio="", compile_s=m.compile_s or "",
                    note=m.failed)
    c = statistics.median(m.cpu)
    w = statistics.median(m.wall)
    ratio = statistics.median(a / b for a, b in zip(m.cpu, ours.cpu))
    rng = f"{min(m.cpu) * 1e3:.2f}-{max(m.cpu) * 1e3:.2f}"
    steps = "" if m.steps is None or m.steps < 0 else str(m.steps)
    rhs = "" if m.n_rhs is None or m.n_rhs < 0 else str(m.n_rhs)
    print(f"{m.name:46s} {m.tol:7.1e} {m.err:8.1e} {steps:>7s} {rhs:>8s} {c * 1e3:10.2f} {rng:>17s} "
          f"{w * 1e3:9.2f} {ratio:7.1f}")
    return dict(group=group, method=m.name, threads=threads, tol=m.tol, error=m.err, steps=steps, rhs=rhs,
                cpu_s=c, cpu_min_s=min(m.cpu), cpu_max_s=max(m.cpu), wall_s=w, ratio=ratio,
                compile_s=m.compile_s or "", note=m.note)


def run_batch(model, dfns, n_chains, rounds, n_threads, single):
    """Ours (simulate_batch, lanes 16, on 1 and on all threads) against diffrax (jax.vmap of the
    single-chain solve, and the M chains stacked into one system) and a loop of the fastest
    single-chain SciPy peer, M = ``n_chains`` chains of benchmarks/batch.py."""
    M = n_chains
    chains, excs, _ = sweep(M)
    strongest = int(np.argmax([e.amplitude_m for e in excs]))
    pick = sorted(set(range(0, M, max(1, M // N_ERR))) | {strongest})
    refb = integrate.simulate_batch([chains[i] for i in pick], [excs[i] for i in pick], model,
                               integrate.Solver("dop853-numba", 1e-13, 1e-13, max_rel_error=None), DURATION, lanes=1)

    def err_rows(v, rows):  # worst error over the picked chains; v[row] is chain pick[k]'s (n_t, N)
        return max(errors.rel_velocity_error(np.asarray(v(r)), refb.v[k]) for k, r in enumerate(rows))

    sub_c, sub_e = [chains[i] for i in pick], [excs[i] for i in pick]
    print(f"batch, M = {M}: tolerance chosen on {len(pick)} of the chains (every {max(1, M // N_ERR)}th and the "
          f"strongest-driven), starting from each method's single-chain tolerance; the error printed in "
          f"the table is then measured on those chains of the full batch")

    def ladder_from(tol):
        return [t for t in LADDER if t <= tol * 1.0001]

    def ours_factory(cs, es, threads):
        def run(tol):
            nb.set_num_threads(threads)
            try:
                r = integrate.simulate_batch(cs, es, model, integrate.Solver("dop853-numba", tol, tol, max_rel_error=None),
                                             DURATION)
            finally:
                nb.set_num_threads(1)
            return r.v, int(r.n_steps.max()), int(r.n_rhs.sum())
        return run

    methods = []  # (method, rounds, layout of v: "mtn" (M, n_t, N) or "tmn")
    ours_factory(chains[:2], excs[:2], n_threads)(1e-6)  # load/compile the parallel wrapper
    m_sub = Method("ours simulate_batch (subset)", ours_factory(sub_c, sub_e, 1))
    choose_tol(m_sub, lambda v: err_rows(lambda r: v[r], range(len(pick))), ladder_from(single["ours"]))
    for threads in sorted({1, n_threads}):
        m = Method(f"ours simulate_batch lanes=16, {threads} thread{'s' if threads > 1 else ''}",
                   ours_factory(chains, excs, threads), note="whole call; steps = max over groups")
        m.threads, m.tol = threads, m_sub.tol
        methods.append((m, rounds, "mtn"))

    if dfns is not None:
        methods += batch_methods(dfns, chains, excs, sub_c, sub_e, model, rounds, n_threads,
                                 single["diffrax Dopri8"], err_rows, len(pick), ladder_from)

    methods.append((odeint_loop_method(chains, excs, model, single["scipy odeint LSODA"]), 1, "mtn"))

    # On a VM whose memory the host backs lazily, the first touch of never-used guest memory costs
    # seconds (benchmarks/batch.py): touch the output size once, so that the first timed round (the
    # only one of the peers that run once) does not charge it to whichever method runs first.
    n_t = int(round(DURATION / integrate.Solver("dop853-numba").dt_sample_s)) + 1
    out_bytes = M * n_t * chains[0].n_particles * 8
    print(f"first touch of {out_bytes / 1e6:.0f} MB (the batch's output size): {first_touch_s(out_bytes):.3f} s; "
          f"again: {first_touch_s(out_bytes):.3f} s")
    for m, _, layout in methods:  # error of the full batch at the chosen tolerance (also a timed run)
        if m.tol is None:
            continue
        (v, steps, n_rhs), t = timed(m.run, m.tol)
        m.add(t)
        m.err = err_rows((lambda r, v=v: v[r]) if layout == "mtn" else (lambda r, v=v: v[:, r]), pick)
        m.steps, m.n_rhs = steps, n_rhs
        del v
    print(f"timing: up to {rounds} interleaved rounds (one for runs over 20 s)")
    for k in range(rounds - 1):  # the timed run above was round 1: forward; then reversed, forward, ...
        for m, reps, _ in (methods[::-1] if k % 2 == 0 else methods):
            if m.tol is not None and k < reps - 1:
                m.time_once()
    return [m for m, _, _ in methods]


if __name__ == "__main__":
    main()
