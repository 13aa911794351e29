"""The SciPy peers of benchmarks/peers.py: ``solve_ivp`` DOP853 and LSODA and ``odeint``
(ODEPACK's LSODA driven from Fortran), each calling the project's right-hand side compiled with
numba; for M chains, ``odeint`` in a loop over the chains."""
from __future__ import annotations

import numba as nb
import numpy as np
from peers_common import DT, DURATION_POINTS, Method, atol_of, numba_rhs
from scipy.integrate import odeint, solve_ivp

from granular_wsl.integrate import compiled, drive


def scipy_methods(chain, exc, model, t_grid):
    """[Method]: solve_ivp DOP853, solve_ivp LSODA and odeint on one chain."""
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


def numba_rhs_args():
    """The project's compiled right-hand side with the chain's parameters as arguments (one
    compiled function for every chain: what a loop over chains calls)."""
    @nb.njit(fastmath={"contract"}, error_model="numpy")
    def rhs(t, y, inv_delta, klin_m, sc, ex):
        dy = np.empty(y.size)
        compiled.rhs(t, y, dy, np.empty(inv_delta.size), inv_delta, klin_m, sc, ex)
        return dy

    return rhs


def odeint_loop_method(chains, excs, model, tol) -> Method:
    """The batch row of SciPy: ``odeint`` once per chain at the single-chain tolerance ``tol``,
    v of shape (M, n_t, N)."""
    n = chains[0].n_particles
    rhs = numba_rhs_args()
    rhs(0.0, np.zeros(2 * n), *compiled.chain_params(chains[0], model)[:3], drive.excitation_params(excs[0]))

    def loop_odeint(tol):
        out = np.empty((len(chains), DURATION_POINTS, n))
        steps = 0
        t_grid = np.arange(DURATION_POINTS) * DT
        for k, (c, e) in enumerate(zip(chains, excs)):
            inv_delta, klin_m, sc = compiled.chain_params(c, model)
            y, info = odeint(rhs, np.zeros(2 * n), t_grid, args=(inv_delta, klin_m, sc, drive.excitation_params(e)),
                             rtol=tol, atol=atol_of(c, e, tol), tfirst=True, full_output=True, mxstep=10**7)
            if info["message"] != "Integration successful.":
                raise RuntimeError(info["message"])
            out[k] = y[:, n:]
            steps = max(steps, int(info["nst"][-1]))
        return out, steps, -1
    m = Method("scipy odeint LSODA, loop over chains", loop_odeint, note="whole call; numba rhs with arguments")
    m.threads, m.tol = 1, tol
    return m
