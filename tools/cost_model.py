"""A lower bound on the run time of ``dop853-numba``: the minimum operation counts of DOP853 with
dense output times this machine's best measured throughput per operation, with the kernels'
own compiler flags. ``benchmarks/speed.py`` holds the kernel against it (it puts ``tools/`` on
``sys.path`` and imports ``cost_model``)."""
from __future__ import annotations

import time

import numba as nb
import numpy as np

from granular_wsl.integrate.base import Simulation
from granular_wsl.integrate.compiled import g_exact, g_series
from granular_wsl.integrate.drive import drive_u0
from granular_wsl.integrate.tableau import (
    N_STAGES,
    N_STAGES_EXTENDED,
    TABLEAU_A,
    TABLEAU_B,
    TABLEAU_D,
    TABLEAU_E3,
    TABLEAU_E5,
)


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_g(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * g_exact((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_gs(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = 0.5 * g_series((x[i] - out[i] * 1e-30) * 1.0001)
    return out[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_fma8(y, X, a, reps):
    n = y.size
    for r in range(reps):
        for i in range(n):
            y[i] += (a[0] * X[0, i] + a[1] * X[1, i] + a[2] * X[2, i] + a[3] * X[3, i]
                     + a[4] * X[4, i] + a[5] * X[5, i] + a[6] * X[6, i] + a[7] * X[7, i])
    return y[0]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})  # as the kernels
def _tp_u0(ex, reps):
    s = 0.0
    for r in range(reps):
        s += drive_u0(r * 1e-9, ex)
    return s


_THROUGHPUT: dict[str, float] = {}


def machine_throughput(refresh: bool = False) -> dict[str, float]:
    """Best measured seconds per operation on this machine (vectorised, L1-resident data, the
    compiler flags of the kernels: FMA contraction allowed):
    ``g`` one dynamic Hertz force by the 11-term series (``g_exact``: by sqrt + div), ``fma`` one multiply-add of an
    8-term axpy kernel (register accumulation, one store per 8 FMAs), ``u0`` one chirp value.
    Measured once per process unless ``refresh`` (on a shared machine the bound, a timing
    itself, is best measured beside the run it bounds)."""
    if _THROUGHPUT and not refresh:
        return dict(_THROUGHPUT)
    n = 2048
    x = np.linspace(-0.01, 0.01, n)
    out = np.zeros(n)
    y = np.zeros(n)
    X = np.random.default_rng(0).standard_normal((8, n))
    a = np.linspace(0.1, 0.8, 8)
    ex = np.array([0.0, 1e-9, 5e3, 3e4, 1e-2, 2e-4])
    _tp_g(x, out, 1), _tp_gs(x, out, 1), _tp_fma8(y, X, a, 1), _tp_u0(ex, 1)

    def best(fn, *args, per):
        t = []
        for _ in range(7):
            t0 = time.thread_time()  # CPU time of this thread: robust on a shared machine
            fn(*args)
            t.append(time.thread_time() - t0)
        return min(t) / per

    reps = 2000
    _THROUGHPUT["g_exact"] = best(_tp_g, x, out, reps, per=reps * n)
    _THROUGHPUT["g"] = best(_tp_gs, x, out, reps, per=reps * n)  # the series path the runs take
    _THROUGHPUT["fma"] = best(_tp_fma8, y, X, a, reps, per=reps * n * 8)
    _THROUGHPUT["u0"] = best(_tp_u0, ex, 200_000, per=200_000)
    return dict(_THROUGHPUT)


def dop853_op_counts(n_particles: int, n_attempts: int, n_dense_steps: int, n_grid: int,
                     n_record: int) -> dict[str, float]:
    """Minimum operation counts of DOP853 (SciPy/Hairer tableau) with 7th-order dense output.

    Per attempted step: 12 right-hand sides, each N-1 Hertz forces g, one u0 and ~2N FMAs of
    assembly; the stage sums need nnz(A[1:12]) + nnz(B) = 58 FMAs per state component and
    the error estimate 16 (E5, E3). Per step with grid points: 3 more right-hand sides, 24
    FMAs (A rows 13-15) + 48 (D) + 9 (F0-F2) per component; each grid point costs 7 FMAs per
    recorded component (Horner). Zero coefficients are not counted.
    """
    n = 2 * n_particles
    A = TABLEAU_A
    nnz_stage = sum(int(np.count_nonzero(A[s, :s])) for s in range(1, N_STAGES)) + int(np.count_nonzero(TABLEAU_B))
    nnz_err = int(np.count_nonzero(TABLEAU_E5)) + int(np.count_nonzero(TABLEAU_E3))
    nnz_dense = sum(int(np.count_nonzero(A[s, :s])) for s in range(N_STAGES + 1, N_STAGES_EXTENDED))
    nnz_dense += int(np.count_nonzero(TABLEAU_D)) + 9
    n_rhs = N_STAGES * n_attempts + 3 * n_dense_steps
    return {
        "g": float(n_rhs * (n_particles - 1)),
        "u0": float(n_rhs),
        "fma": float(n_rhs * 2 * n_particles + n_attempts * (nnz_stage + nnz_err + 1) * n
                     + n_dense_steps * nnz_dense * n + n_grid * 7 * n_record),
        "fma_rhs": float(n_rhs * 2 * n_particles),
        "fma_stages": float(n_attempts * (nnz_stage + nnz_err + 1) * n),
        "fma_dense": float(n_dense_steps * nnz_dense * n + n_grid * 7 * n_record),
    }


def dop853_lower_bound_s(sim: Simulation, n_particles: int, n_record: int) -> dict[str, float]:
    """Lower bound on the run time of ``sim`` (a dop853-numba run): op counts of
    :func:`dop853_op_counts` at its step count times :func:`machine_throughput`, in s."""
    tp = machine_throughput()
    n_attempts = sim.n_steps + int(sim.extra.get("n_rejected", 0))
    n_grid = sim.t.size - 1
    n_dense = min(sim.n_steps, n_grid)
    c = dop853_op_counts(n_particles, n_attempts, n_dense, n_grid, n_record)
    rhs = c["g"] * tp["g"] + c["u0"] * tp["u0"] + c["fma_rhs"] * tp["fma"]
    stages = c["fma_stages"] * tp["fma"]
    dense = c["fma_dense"] * tp["fma"]
    return {"rhs_s": rhs, "stages_s": stages, "dense_s": dense, "total_s": rhs + stages + dense, **tp}

