"""The stiff path: ``radau-numba`` (the compiled Radau IIA of ``granular_wsl.radau``) against SciPy
``Radau`` with the Python right-hand side and finite-difference Jacobian (and with the analytic
Jacobian), on the stability suite's two stiff cases (0.5 ms, the paper's chain with k_wall = 1e12 N/m,
and with tau = 1e-8 s), side by side, at rtol = 1e-8 and 1e-10. Prints wall time (best of 3),
steps, right-hand sides, Jacobians and the velocity difference between the two; the last line
is the smallest speed-up.

    python benchmarks/stiff.py          # ~15 s (+10 s compile on a cold cache)
"""
from __future__ import annotations

import argparse

from harness import host_line, timed
from paper import paper_problem

from granular_wsl import integrate
from granular_wsl.analysis import errors
from granular_wsl.integrate import Solver, scipy_methods
from granular_wsl.physics.motion import Model

T = 0.5e-3


def run(chain, exc, model, solver, reps=3):
    """(best wall s of ``reps`` calls, the last simulation)."""
    runs = [timed(integrate.simulate, chain, exc, model, solver, T) for _ in range(reps)]
    return min(t.wall_s for _, t in runs), runs[-1][0]


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    print(host_line())
    chain, exc, model = paper_problem(T)
    cases = {"k_wall = 1e12 N/m": (chain.with_(k_wall=1e12), model), "tau = 1e-8 s": (chain, Model("hertz", 1e-8))}
    integrate.simulate(chain, exc, model, Solver("radau-numba", 1e-6, 1e-6, max_rel_error=None), 2e-6)  # compile / load
    ratios = []
    for name, (c, m) in cases.items():
        for rtol in (1e-8, 1e-10):
            sims = {}
            for label, method, fd in (("Radau, Python rhs, FD Jacobian", "Radau", True),
                                      ("Radau, Python rhs, analytic J", "Radau", False),
                                      ("radau-numba", "radau-numba", False)):
                saved = scipy_methods.IMPLICIT_METHODS
                if fd:  # the SciPy default: Jacobian by finite differences
                    scipy_methods.IMPLICIT_METHODS = ()
                try:
                    wall, sim = run(c, exc, m, Solver(method, rtol, rtol, max_rel_error=None))
                finally:
                    scipy_methods.IMPLICIT_METHODS = saved
                sims[label] = (wall, sim)
                print(f"{name:18s} rtol={rtol:.0e}  {label:31s} {wall:7.3f} s  steps {sim.n_steps:5d}  "
                      f"rhs {sim.n_rhs:6d}  jac {sim.extra.get('n_jac', '-')}")
            w_ref, s_ref = sims["Radau, Python rhs, FD Jacobian"]
            w_fast, s_fast = sims["radau-numba"]
            diff = errors.rel_velocity_error(s_fast.v, s_ref.v)
            ratios.append(w_ref / w_fast)
            print(f"  -> speed-up {w_ref / w_fast:.1f}x, max|v - v_ref|/max|v_ref| = {diff:.1e}")
    print(f"smallest speed-up of radau-numba over SciPy Radau (Python rhs, FD Jacobian): {min(ratios):.1f}")
    print(host_line())


if __name__ == "__main__":
    main()
