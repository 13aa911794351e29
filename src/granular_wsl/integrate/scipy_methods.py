"""SciPy's integrators (``scipy.integrate.RK45``, ``DOP853``, ``LSODA``, ``Radau``, ``BDF``,
``RK23``, through their public ``OdeSolver`` interface) on the Python right-hand side of Eq. (4),
``physics.motion.make_rhs``: the reference path the compiled methods are tested against. The
implicit ones get the analytic Jacobian (``physics.motion.make_jacobian``) instead of finite
differences."""
from __future__ import annotations

import time
from typing import Callable

import numpy as np
import scipy.integrate
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, actuator_displacement
from ..physics.motion import Model, initial_state, make_jacobian, make_rhs, wall_force
from .base import Simulation, SimulationError, Solver, atol_vector, sample_grid
from .methods import METHODS

#: SciPy methods that use a Jacobian (given analytically by ``make_jacobian``)
IMPLICIT_METHODS: tuple[str, ...] = ("Radau", "BDF", "LSODA")


#: above this many particles the Jacobian is passed as a sparse matrix (Radau, BDF)
SPARSE_JACOBIAN_FROM = 100



def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float) -> Simulation:
    """Integrate Eq. (4) from ``physics.motion.initial_state`` with SciPy's ``solver.method`` and sample its dense output
    every ``dt_sample_s``. Raises SimulationError if the solver fails or a state is non-finite."""
    if METHODS[solver.method].module != "scipy_methods":
        raise ValueError(f"scipy_methods.run: {solver.method!r} is not a SciPy method")
    n = chain.n_particles
    _, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    atol = atol_vector(chain, exc, solver)
    jac = None
    if solver.method in IMPLICIT_METHODS:  # analytic Jacobian instead of finite differences
        jac = make_jacobian(chain, exc, model, sparse=solver.method != "LSODA" and n > SPARSE_JACOBIAN_FROM)
    y, stats = integrate_scipy(solver.method, make_rhs(chain, exc, model), jac, t_grid, atol, solver,
                               y0=initial_state(chain, exc))
    u, v = y[:, :n], y[:, n:]
    return Simulation(t=t_grid, u=u, v=v, u0=actuator_displacement(exc, t_grid),
                      f_wall=wall_force(chain, u[:, -1], model), solver=f"scipy.{solver.method}",
                      rtol=solver.rtol, atol=solver.atol, n_steps=stats["n_steps"],
                      n_rhs=stats["n_rhs"], wall_time_s=stats["wall_s"],
                      extra={"n_jac": stats["n_jac"]} if jac is not None else {})


def integrate_scipy(method: str, rhs: Callable, jac: Callable | None, t_grid: NDArray[np.float64],
                    atol: NDArray[np.float64], solver: Solver,
                    y0: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], dict]:
    """Step SciPy's ``method`` from ``y0`` (None: 0, the chain at rest in static equilibrium) at
    t = 0 and sample its dense output on ``t_grid``.

    Returns the (n_t, 2N) samples and {n_steps, n_rhs, n_jac, wall_s}. Raises SimulationError
    if the solver fails or a state is non-finite."""
    n2 = atol.size
    n_t = t_grid.size
    cls = getattr(scipy.integrate, method)  # the public OdeSolver class of that name
    y0 = np.zeros(n2) if y0 is None else np.asarray(y0, dtype=float)
    y = np.zeros((n_t, n2))
    y[0] = y0
    start = time.perf_counter()
    options = {} if jac is None else {"jac": jac}
    ode = cls(rhs, 0.0, y0.copy(), t_grid[-1], rtol=solver.rtol, atol=atol,
              max_step=solver.max_step_s, **options)
    n_steps = 0
    i = 1  # y[0] = y0
    while ode.status == "running":
        msg = ode.step()
        if ode.status == "failed":
            raise SimulationError(f"{method} failed at t = {ode.t:.6g} s: {msg}")
        n_steps += 1
        if not np.all(np.isfinite(ode.y)):
            raise SimulationError(f"{method}: non-finite state at t = {ode.t:.6g} s "
                                  f"(step {n_steps}); lower rtol/atol or use a stiff method")
        j = np.searchsorted(t_grid, ode.t, side="right")
        if j > i:
            y[i:j] = ode.dense_output()(t_grid[i:j]).T
            i = j
    wall = time.perf_counter() - start
    if i < n_t:
        raise SimulationError(f"{method} stopped at t = {ode.t:.6g} s before {t_grid[-1]:.6g} s")
    if not np.all(np.isfinite(y)):
        raise SimulationError(f"{method}: non-finite sampled values")
    return y, {"n_steps": n_steps, "n_rhs": int(ode.nfev), "n_jac": int(getattr(ode, "njev", 0)), "wall_s": wall}

