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

Timing: methods run in interleaved rounds (ours, then every peer, repeated), so a change of the
load on a shared machine hits all of them alike (runs over 20 s are timed once). Times are the
process CPU time (all threads: what the run costs), median [min-max] over the rounds, wall
time beside. Ours and the numba callables run on one thread; JAX/XLA keeps its default thread
pool (its CPU time over all threads is what is compared); the batch table also gives ours on
all numba threads. Ratio = median over the rounds of (method time / ours in the same round),
so > 1 means ours is faster; batch ratios are against ours on one thread. The last line is
``fastest peer / ours: single <r1>x, batch <r2>x`` (the smallest ratio of each table).
The table also goes to ``--out`` (CSV).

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
import time
from pathlib import Path

import numba as nb
import numpy as np
from scipy.integrate import odeint, solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from batch import sweep  # noqa: E402  (the chain family of benchmarks/batch.py)
from paper import paper_problem

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import compiled, dop853
from granular_wsl.physics import motion

TARGET = 1e-6
DURATION = 10e-3
DT = 1e-6
M = 256
N_ERR = 32  # chains of the batch whose error is measured (every M/N_ERR-th, plus the strongest-driven)
DURATION_POINTS = int(round(DURATION / DT)) + 1
LADDER = [10 ** (-k / 2) for k in range(10, 25)]  # 1e-5 ... 1e-12


# ----------------------------------------------------------------------------------------------
# timing
# ----------------------------------------------------------------------------------------------
def timed(fn):
    """(result, process CPU seconds, wall seconds) of fn()."""
    c0 = time.process_time()
    w0 = time.perf_counter()
    res = fn()
    return res, time.process_time() - c0, time.perf_counter() - w0


class Method:
    """One row of the table: a callable run(tol) -> (v on the grid, steps), its chosen tolerance."""

    def __init__(self, name, run, group="single", note=""):
        self.name, self.run, self.group, self.note = name, run, group, note
        self.tol = self.err = self.steps = self.n_rhs = None
        self.cpu, self.wall = [], []
        self.compile_s = None
        self.failed = None

    def time_once(self):
        _, c, w = timed(lambda: self.run(self.tol))
        self.cpu.append(c)
        self.wall.append(w)


def choose_tol(m: Method, error_of, ladder=LADDER, max_seconds=60.0) -> None:
    """Loosest tolerance of the ladder whose error is <= TARGET (prints the ladder)."""
    spent = 0.0
    for tol in ladder:
        try:
            (v, steps, n_rhs), c, w = timed(lambda: m.run(tol))
        except Exception as e:  # a peer failing at a loose tolerance is a result, not a crash
            print(f"  {m.name:38s} tol={tol:.1e}: failed ({type(e).__name__}: {str(e)[:100]})")
            continue
        spent += w
        err = error_of(v)
        print(f"  {m.name:38s} tol={tol:.1e}: error {err:.2e}, {steps} steps, {n_rhs} rhs, {w:.3f} s wall")
        if err <= TARGET:
            m.tol, m.err, m.steps, m.n_rhs = tol, err, steps, n_rhs
            return
        if spent > max_seconds:
            break
    m.failed = f"no tolerance down to {ladder[-1]:.0e} reached {TARGET:.0e} within {max_seconds:.0f} s"
    print(f"  {m.name}: {m.failed}")


# ----------------------------------------------------------------------------------------------
# the project's right-hand side, compiled, for SciPy and CVODE
# ----------------------------------------------------------------------------------------------
def numba_rhs(chain, exc, model):
    """(rhs(t, y) -> dy, rhs_into(t, y, dy)): numba-compiled ``compiled.rhs`` with this chain's
    parameters frozen into the code (no argument unpacking per call)."""
    inv_delta, klin_m, sc = compiled.chain_params(chain, model)
    ex = compiled.excitation_params(exc)
    nc = chain.n_particles - 1

    @nb.njit(fastmath={"contract"}, error_model="numpy")
    def rhs_into(t, y, dy):
        compiled.rhs(t, y, dy, np.empty(nc), inv_delta, klin_m, sc, ex)

    @nb.njit(fastmath={"contract"}, error_model="numpy")
    def rhs(t, y):
        dy = np.empty(y.size)
        rhs_into(t, y, dy)
        return dy

    return rhs, rhs_into


def atol_of(chain, exc, tol):
    n = chain.n_particles
    A, om = motion.velocity_scale(chain, exc)
    return np.r_[np.full(n, tol * A), np.full(n, tol * A * om)]


def scipy_methods(chain, exc, model, t_grid):
    n = chain.n_particles
    rhs, _ = numba_rhs(chain, exc, model)
    rhs(0.0, np.zeros(2 * n))  # compile
    y0 = np.zeros(2 * n)

    def ivp(method):
        def run(tol):
            sol = solve_ivp(rhs, (0.0, t_grid[-1]), y0, method=method, t_eval=t_grid, rtol=tol,
                            atol=atol_of(chain, exc, tol))
            if not sol.success:
                raise RuntimeError(sol.message)
            return sol.y[n:].T, -1, int(sol.nfev)
        return run

    def run_odeint(tol):
        y, info = odeint(rhs, y0, t_grid, rtol=tol, atol=atol_of(chain, exc, tol), tfirst=True,
                         full_output=True, mxstep=10**7)
        if info["message"] != "Integration successful.":
            raise RuntimeError(info["message"])
        return y[:, n:], int(info["nst"][-1]), int(info["nfe"][-1])

    return [Method("scipy solve_ivp DOP853 (numba rhs)", ivp("DOP853")),
            Method("scipy solve_ivp LSODA (numba rhs)", ivp("LSODA")),
            Method("scipy odeint LSODA (numba rhs)", run_odeint)]


def cvode_methods(chain, exc, model, t_grid):
    try:
        from sksundae.cvode import CVODE
    except ImportError as e:
        return [], f"scikit-sundae not importable: {e}"
    n = chain.n_particles
    _, rhs_into = numba_rhs(chain, exc, model)
    y_ro = np.zeros(2 * n)
    y_ro.flags.writeable = False  # CVODE hands the state over read-only: compile that signature
    rhs_into(0.0, y_ro, np.zeros(2 * n))
    rhs_into(0.0, np.zeros(2 * n), np.zeros(2 * n))

    def make(method):
        def run(tol):
            solver = CVODE(rhs_into, method=method, rtol=tol, atol=atol_of(chain, exc, tol),
                           max_num_steps=10**7, linsolver="dense")
            sol = solver.solve(t_grid, np.zeros(2 * n))
            if not sol.success:
                raise RuntimeError(sol.message)
            return sol.y[:, n:], -1, int(sol.nfev)
        return run

    return [Method("SUNDIALS CVODE Adams (numba rhs)", make("Adams")),
            Method("SUNDIALS CVODE BDF (numba rhs)", make("BDF"),
                   note="rhs excludes the finite-difference Jacobian's")], ""


# ----------------------------------------------------------------------------------------------
# diffrax
# ----------------------------------------------------------------------------------------------
def jax_params(chains, excs, model):
    """Stacked per-chain parameters for the JAX right-hand side (leading axis: chain)."""
    rows = []
    for c, e in zip(chains, excs):
        inv_delta, _, sc = compiled.chain_params(c, model)
        A, om = motion.velocity_scale(c, e)
        n = c.n_particles
        rows.append(dict(inv_delta=inv_delta, F0m=sc[compiled.P_F0M], invda=sc[compiled.P_INVDA],
                         invde=sc[compiled.P_INVDE], damp=sc[compiled.P_DAMP],
                         scale=np.r_[np.full(n, A), np.full(n, A * om)],
                         ex=compiled.excitation_params(e)))
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}


def diffrax_setup(n, t_grid):
    """jit-compiled solve(params, tol) for one chain and its vmap over chains, per solver name."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import diffrax
    import jax.numpy as jnp

    def u0(t, ex):  # excitation.actuator_displacement, chirp branch
        A, f1, f2, T, r = ex[1], ex[2], ex[3], ex[4], ex[5]
        phase = 2 * jnp.pi * (f1 * t + (f2 - f1) * t**2 / (2 * T))
        w = jnp.where(t < r, jnp.sin(jnp.pi * t / (2 * r)) ** 2, 1.0)
        w = jnp.where(t > T - r, jnp.sin(jnp.pi * (T - t) / (2 * r)) ** 2, w)
        return jnp.where((t >= 0) & (t <= T), A * w * jnp.sin(phase), 0.0)

    def rhs(t, z, p):  # z = y / scale (scalar atol = the project's per-component atol)
        y = z * p["scale"]
        u, v = y[:n], y[n:]
        x = jnp.maximum((u[:-1] - u[1:]) * p["inv_delta"], -1.0)
        s = jnp.sqrt(1.0 + x)
        f = p["F0m"] * (x * (2.0 + x + s) / (1.0 + s))  # F0 g(x) / m, g = (1+x)^1.5 - 1
        fa = p["F0m"] * jnp.maximum((u0(t, p["ex"]) - u[0]) * p["invda"], -1.0)
        fe = p["F0m"] * jnp.maximum(u[-1] * p["invde"], -1.0)
        acc = jnp.concatenate([(fa - f[0])[None], f[:-1] - f[1:], (f[-1] - fe)[None]]) - p["damp"] * v
        return jnp.concatenate([v, acc]) / p["scale"]

    ts = jnp.asarray(t_grid)
    solvers = {"Dopri8": diffrax.Dopri8(), "Tsit5": diffrax.Tsit5()}
    fns = {}
    for name, solver in solvers.items():
        def solve(p, tol, solver=solver):
            sol = diffrax.diffeqsolve(
                diffrax.ODETerm(rhs), solver, t0=0.0, t1=ts[-1], dt0=None, y0=jnp.zeros(2 * n), args=p,
                saveat=diffrax.SaveAt(ts=ts, fn=lambda t, z, p: z[n:] * p["scale"][n:]),
                stepsize_controller=diffrax.PIDController(rtol=tol, atol=tol),
                max_steps=2_000_000)
            return sol.ys, sol.stats["num_steps"]

        def solve_stacked(p, tol, solver=solver):  # the M chains as one system, one step size
            sol = diffrax.diffeqsolve(
                diffrax.ODETerm(jax.vmap(rhs, in_axes=(None, 0, 0))), solver, t0=0.0, t1=ts[-1], dt0=None,
                y0=jnp.zeros((p["scale"].shape[0], 2 * n)), args=p,
                saveat=diffrax.SaveAt(ts=ts, fn=lambda t, z, p: z[:, n:] * p["scale"][:, n:]),
                stepsize_controller=diffrax.PIDController(  # every chain meets its own tolerance
                    rtol=tol, atol=tol, norm=lambda e: jnp.max(jnp.sqrt(jnp.mean(e**2, axis=1)))),
                max_steps=2_000_000)
            return sol.ys, sol.stats["num_steps"]  # ys: (n_t, M, N)
        fns[name] = (jax.jit(solve), jax.jit(jax.vmap(solve, in_axes=(0, None))), jax.jit(solve_stacked))
    return fns, jax


def diffrax_methods(chain, exc, model, t_grid):
    try:
        fns, jax = diffrax_setup(chain.n_particles, t_grid)
    except ImportError as e:
        return [], None, f"diffrax/jax not importable: {e}"
    p1 = {k: v[0] for k, v in jax_params([chain], [exc], model).items()}
    methods = []
    for name, (one, _, _) in fns.items():
        def run(tol, one=one):
            ys, steps = one(p1, tol)
            return np.asarray(jax.block_until_ready(ys)), int(steps), -1
        m = Method(f"diffrax {name} (jit)", run)
        _, c, w = timed(lambda: run(1e-6))
        m.compile_s = w
        methods.append(m)
    return methods, fns, ""


# ----------------------------------------------------------------------------------------------
def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/benchmarks/peers.csv", help="CSV of the table")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved timing rounds (single chain)")
    ap.add_argument("--batch-rounds", type=int, default=3, help="interleaved timing rounds (batch)")
    ap.add_argument("--no-batch", action="store_true", help="skip the M = 256 comparison")
    ap.add_argument("--chains", type=int, default=256, help="M, chains in the batch comparison (default 256)")
    args = ap.parse_args()
    globals()["M"] = args.chains
    dop853.specialise_kernels([21])  # the paper chain's kernels, as the pipeline's jobs run them
    n_threads = nb.get_num_threads()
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
    for _ in range(args.rounds):
        for m in [ours] + live:
            m.time_once()

    rows = [ours] + peers
    batch_rows = []
    if not args.no_batch:
        single = {"ours": ours.tol, "scipy odeint LSODA": next(m.tol for m in peers if m.name.startswith("scipy odeint"))}
        single.update({m.name.replace(" (jit)", ""): m.tol for m in dmeth})
        batch_rows = run_batch(model, dfns, args.batch_rounds, n_threads, single)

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
        print(f"\nbatch, M = {M} chains (times per batch; ratio = time / ours on one thread)")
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


def numba_rhs_args():
    """The project's compiled right-hand side with the chain's parameters as arguments (one
    compiled function for every chain: what a loop over chains calls)."""
    @nb.njit(fastmath={"contract"}, error_model="numpy")
    def rhs(t, y, inv_delta, klin_m, sc, ex):
        dy = np.empty(y.size)
        compiled.rhs(t, y, dy, np.empty(inv_delta.size), inv_delta, klin_m, sc, ex)
        return dy

    return rhs


def run_batch(model, dfns, rounds, n_threads, single):
    """Ours (simulate_batch, lanes 16, on 1 and on all threads) against diffrax (jax.vmap of the
    single-chain solve, and the M chains stacked into one system) and a loop of the fastest
    single-chain SciPy peer, M chains of benchmarks/batch.py."""
    chains, excs, _ = sweep(M)
    n = chains[0].n_particles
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
        import jax

        pf = jax_params(chains, excs, model)
        ps = jax_params(sub_c, sub_e, model)
        name = "Dopri8"  # Tsit5 needs 5x more steps than Dopri8 at 1e-6 (single-chain table)
        _, many, stacked = dfns[name]
        for label, fn, layout, reps in ((f"diffrax {name} jax.vmap", many, "mtn", 1),
                                        (f"diffrax {name} M chains as one system", stacked, "tmn", rounds)):
            def run_on(p, fn=fn):
                def run(tol):
                    ys, steps = fn(p, tol)
                    return np.asarray(jax.block_until_ready(ys)), int(np.max(steps)), -1
                return run
            m = Method(label, run_on(pf), note="whole call; " + ("steps = max over chains" if layout == "mtn"
                                                                  else "one step size for all chains"))
            m.threads = n_threads
            _, _, m.compile_s = timed(lambda: run_on(pf)(1e-6))
            ms = Method(label + " (subset)", run_on(ps))
            if layout == "mtn":
                choose_tol(ms, lambda v: err_rows(lambda r: v[r], range(len(pick))),
                           ladder_from(single[f"diffrax {name}"]), max_seconds=120)
            else:
                choose_tol(ms, lambda v: err_rows(lambda r: v[:, r], range(len(pick))),
                           ladder_from(single[f"diffrax {name}"]), max_seconds=120)
            m.tol, m.failed = ms.tol, ms.failed
            methods.append((m, reps, layout))

    rhs = numba_rhs_args()
    rhs(0.0, np.zeros(2 * n), *compiled.chain_params(chains[0], model)[:3], compiled.excitation_params(excs[0]))

    def loop_odeint(tol):
        out = np.empty((M, DURATION_POINTS, n))
        steps = 0
        t_grid = np.arange(DURATION_POINTS) * DT
        for k, (c, e) in enumerate(zip(chains, excs)):
            inv_delta, klin_m, sc = compiled.chain_params(c, model)
            y, info = odeint(rhs, np.zeros(2 * n), t_grid, args=(inv_delta, klin_m, sc, compiled.excitation_params(e)),
                             rtol=tol, atol=atol_of(c, e, tol), tfirst=True, full_output=True, mxstep=10**7)
            if info["message"] != "Integration successful.":
                raise RuntimeError(info["message"])
            out[k] = y[:, n:]
            steps = max(steps, int(info["nst"][-1]))
        return out, steps, -1
    m = Method("scipy odeint LSODA, loop over chains", loop_odeint, note="whole call; numba rhs with arguments")
    m.threads, m.tol = 1, single["scipy odeint LSODA"]
    methods.append((m, 1, "mtn"))

    for m, _, layout in methods:  # error of the full batch at the chosen tolerance (also a timed run)
        if m.tol is None:
            continue
        (v, steps, n_rhs), c, w = timed(lambda: m.run(m.tol))
        m.cpu.append(c)
        m.wall.append(w)
        m.err = err_rows((lambda r, v=v: v[r]) if layout == "mtn" else (lambda r, v=v: v[:, r]), pick)
        m.steps, m.n_rhs = steps, n_rhs
        del v
    print(f"timing: up to {rounds} interleaved rounds (one for runs over 20 s)")
    for k in range(rounds - 1):
        for m, reps, _ in methods:
            if m.tol is not None and k < reps - 1:
                m.time_once()
    return [m for m, _, _ in methods]


if __name__ == "__main__":
    main()
