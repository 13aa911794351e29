"""What the peer benchmarks share (benchmarks/peers.py and its families ``peers_jax``,
``peers_sundials``, ``peers_scipy``): the problem's sizes and the tolerance ladder, one table row
(``Method``) and how its tolerance is chosen, and the project's right-hand side compiled with numba
with the chain's parameters frozen in (what SciPy and CVODE call)."""
from __future__ import annotations

import numba as nb
import numpy as np
from harness import Timing, timed

from granular_wsl.integrate import compiled, drive
from granular_wsl.physics import motion

TARGET = 1e-6
DURATION = 10e-3
DT = 1e-6
N_ERR = 32  # chains of the batch whose error is measured (every M/N_ERR-th, plus the strongest-driven)
DURATION_POINTS = int(round(DURATION / DT)) + 1
LADDER = [10 ** (-k / 2) for k in range(10, 25)]  # 1e-5 ... 1e-12


class Method:
    """One row of the table: a callable run(tol) -> (v on the grid, steps, rhs), its chosen
    tolerance, and its timings (process CPU and wall seconds, one per round)."""

    def __init__(self, name, run, group="single", note=""):
        self.name, self.run, self.group, self.note = name, run, group, note
        self.tol = self.err = self.steps = self.n_rhs = None
        self.cpu, self.wall = [], []
        self.compile_s = None
        self.failed = None
        self.threads = 1

    def add(self, t: Timing) -> None:
        self.cpu.append(t.cpu_s)
        self.wall.append(t.wall_s)

    def time_once(self) -> None:
        _, t = timed(self.run, self.tol)
        self.add(t)


def choose_tol(m: Method, error_of, ladder=LADDER, max_seconds=60.0) -> None:
    """Loosest tolerance of the ladder whose error is <= TARGET (prints the ladder)."""
    spent = 0.0
    for tol in ladder:
        try:
            (v, steps, n_rhs), t = timed(m.run, tol)
        except Exception as e:  # a peer failing at a loose tolerance is a result, not a crash
            print(f"  {m.name:38s} tol={tol:.1e}: failed ({type(e).__name__}: {str(e)[:100]})")
            continue
        spent += t.wall_s
        err = error_of(v)
        print(f"  {m.name:38s} tol={tol:.1e}: error {err:.2e}, {steps} steps, {n_rhs} rhs, {t.wall_s:.3f} s wall")
        if err <= TARGET:
            m.tol, m.err, m.steps, m.n_rhs = tol, err, steps, n_rhs
            return
        if spent > max_seconds:
            break
    m.failed = f"no tolerance down to {ladder[-1]:.0e} reached {TARGET:.0e} within {max_seconds:.0f} s"
    print(f"  {m.name}: {m.failed}")


def numba_rhs(chain, exc, model):
    """(rhs(t, y) -> dy, rhs_into(t, y, dy)): numba-compiled ``compiled.rhs`` with this chain's
    parameters frozen into the code (no argument unpacking per call)."""
    inv_delta, klin_m, sc = compiled.chain_params(chain, model)
    ex = drive.excitation_params(exc)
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
    """The per-component absolute tolerance of ``integrate.Solver``: tol*A on displacements,
    tol*A*omega_max on velocities."""
    n = chain.n_particles
    A, om = motion.velocity_scale(chain, exc)
    return np.r_[np.full(n, tol * A), np.full(n, tol * A * om)]
