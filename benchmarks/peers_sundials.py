"""The SUNDIALS peers of benchmarks/peers.py: CVODE through scikit-sundae, BDF and Adams (dense
linear solver for BDF's Newton iteration, finite-difference Jacobian), calling the project's
right-hand side compiled with numba (scikit-sundae takes a Python callable, no C function)."""
from __future__ import annotations

import numpy as np
from peers_common import Method, atol_of, numba_rhs


def cvode_methods(chain, exc, model, t_grid):
    """([Method], why not): CVODE Adams and BDF on one chain; no methods and the reason when
    scikit-sundae does not import."""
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
