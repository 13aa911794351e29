"""The JAX peers of benchmarks/peers.py: diffrax (64-bit) Dopri8 and Tsit5, jit-compiled (first
call = compile + one run, kept apart), SaveAt on the grid, with the project's right-hand side
written in jax.numpy (same formulas). One chain; for M chains, Dopri8 under ``jax.vmap`` (each
chain its own steps) and the M chains stacked into one system (one step size, accepted when every
chain's own error norm is below 1, as our lanes). diffrax takes a scalar atol: it integrates the
state divided by the project's per-component scales (the same error weights)."""
from __future__ import annotations

import numpy as np
from harness import timed
from peers_common import Method, choose_tol

from granular_wsl.integrate import compiled, drive
from granular_wsl.physics import motion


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
                         ex=drive.excitation_params(e)))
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
    """([Method], the compiled solves per solver name, why not): the single-chain rows, each
    compiled by one first call (its wall time in ``compile_s``); no methods and the reason when
    diffrax or JAX does not import."""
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
        _, t = timed(run, 1e-6)
        m.compile_s = t.wall_s
        methods.append(m)
    return methods, fns, ""


def batch_methods(dfns, chains, excs, sub_c, sub_e, model, rounds, n_threads, single_tol, err_rows, n_pick,
                  ladder_from):
    """[(Method, rounds, layout of v)] of diffrax Dopri8 on the M chains: under ``jax.vmap``
    (v (M, n_t, N), timed once) and stacked into one system (v (n_t, M, N), ``rounds`` times).
    Each tolerance is chosen on the subset ``sub_c`` (``err_rows(v_of_row, rows)``: the worst
    error over its ``n_pick`` chains) down the ladder from ``single_tol``."""
    import jax

    pf = jax_params(chains, excs, model)
    ps = jax_params(sub_c, sub_e, model)
    name = "Dopri8"  # Tsit5 needs 5x more steps than Dopri8 at 1e-6 (single-chain table)
    _, many, stacked = dfns[name]
    methods = []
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
        _, t = timed(run_on(pf), 1e-6)
        m.compile_s = t.wall_s
        ms = Method(label + " (subset)", run_on(ps))
        if layout == "mtn":
            choose_tol(ms, lambda v: err_rows(lambda r: v[r], range(n_pick)),
                       ladder_from(single_tol), max_seconds=120)
        else:
            choose_tol(ms, lambda v: err_rows(lambda r: v[:, r], range(n_pick)),
                       ladder_from(single_tol), max_seconds=120)
        m.tol, m.failed = ms.tol, ms.failed
        methods.append((m, reps, layout))
    return methods
