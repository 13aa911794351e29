"""Angle-tolerance nonlinear checks: SciPy reference path (one integrate.simulate per chain)
against the batch integrator (integrate.simulate_batch, all chains in one call), side by side.

Same study, same realisations (seed 0, +-1.25 deg), one GMSP per WSL: 3 * N_SAMPLES chains,
7.3 ms each. Prints both wall times, their ratio, and the largest frequency difference between
the two paths (they integrate the same equations; the ring-down peak should agree to << 1 Hz).

    python benchmarks/bench_sweeps.py        # ~20 s (first call compiles numba if the cache is cold)
"""
from __future__ import annotations

import time

import numpy as np

from granular_wsl import (
    fast,  # noqa: F401  (registers the compiled method)
    )
from granular_wsl.integrate import Solver
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.sweeps import angle_tolerance_nonlinear

N_SAMPLES = 8
ANGLES = [90, 5, 90, 7.5, 90, 15] + [90, 40] * 7
MAT = Material(2187.0, 7.2e10, 0.17, 9e-3, 1.8e-2)
BND = Boundary(4.2e7, 1.5e8)


def run(method: str):
    t = time.perf_counter()
    df = angle_tolerance_nonlinear(ANGLES, MAT, 100.0, BND, 1.25, N_SAMPLES, 0, N_SAMPLES, 3.8e-9,
                                   Model("hertz", 12.5e-3), Solver(method, 1e-8, 1e-8, 1e-6, max_rel_error=None),
                                   0.82e-3, 4e-3)
    return time.perf_counter() - t, df


if __name__ == "__main__":
    run("dop853-numba")  # warm the compile cache; not timed
    t_ref, ref = run("DOP853")
    t_fast, fst = run("dop853-numba")
    n = len(ref)
    print(f"{n} chains, 7.3 ms each")
    print(f"scipy DOP853 loop      : {t_ref:8.3f} s  ({t_ref / n * 1e3:.1f} ms/chain)")
    print(f"integrate.simulate_batch    : {t_fast:8.3f} s  ({t_fast / n * 1e3:.1f} ms/chain)")
    print(f"speed-up               : {t_ref / t_fast:8.1f}x")
    print(f"max |f_fast - f_scipy| : {np.max(np.abs(fst['freq_hz'].to_numpy() - ref['freq_hz'].to_numpy())):.3g} Hz")
