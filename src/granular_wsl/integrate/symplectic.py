"""Fixed-step symplectic integrators for undamped runs of Eq. (4): Stormer-Verlet (``verlet``,
order 2) and its Yoshida triple-jump composition (``yoshida4``, order 4), compiled with numba on
the right-hand side of ``compiled``. Their energy error stays bounded instead of drifting."""
from __future__ import annotations

import math
import time

import numba as nb
import numpy as np

from ..physics.chain import Chain
from ..physics.excitation import Excitation, actuator_displacement
from ..physics.motion import Model, wall_force
from .base import Simulation, SimulationError, Solver, sample_grid
from .compiled import BAD_EXCITATION, STATUS_TEXT, chain_params, rhs
from .drive import EX_V1, excitation_params, kind_known

_YOSHIDA_W1 = 1.0 / (2.0 - 2.0 ** (1.0 / 3.0))


_YOSHIDA_W0 = -(2.0 ** (1.0 / 3.0)) / (2.0 - 2.0 ** (1.0 / 3.0))


@nb.njit(cache=True, error_model="numpy")
def _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex):
    n = u.size
    for i in range(n):
        y[i] = u[i]
        y[n + i] = 0.0
    rhs(t, y, dy, f, inv_delta, klin_m, sc, ex)
    for i in range(n):
        a[i] = dy[n + i]


@nb.njit(cache=True, error_model="numpy")
def _symplectic_core(inv_delta, klin_m, sc, ex, h, substeps, n_t, coeffs, out_u, out_v):
    """Kick-drift-kick Verlet composed with ``coeffs`` (Yoshida) on a fixed step h. Returns
    (status, n_rhs): 0 done, 1 a non-finite state, 2 an unknown excitation kind code."""
    if not kind_known(ex[0]):
        return 2, 0
    n = inv_delta.size + 1
    u = np.zeros(n)
    v = np.zeros(n)
    v[0] = ex[EX_V1]  # y(0): 0 but particle 1's velocity
    a = np.zeros(n)
    y = np.empty(2 * n)
    dy = np.empty(2 * n)
    f = np.empty(n - 1)
    t = 0.0
    _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex)
    n_rhs = 1
    for k in range(n):
        out_u[0, k] = u[k]
        out_v[0, k] = v[k]
    for jg in range(1, n_t):
        for s in range(substeps):
            for c in coeffs:
                hc = c * h
                for i in range(n):
                    v[i] += 0.5 * hc * a[i]
                    u[i] += hc * v[i]
                t += hc
                _accel(t, u, a, y, dy, f, inv_delta, klin_m, sc, ex)
                n_rhs += 1
                for i in range(n):
                    v[i] += 0.5 * hc * a[i]
        t = jg * (h * substeps)  # no drift of the clock
        for i in range(n):
            out_u[jg, i] = u[i]
            out_v[jg, i] = v[i]
            if not math.isfinite(u[i]) or not math.isfinite(v[i]):
                return 1, n_rhs
    return 0, n_rhs


def simulate_symplectic(chain: Chain, exc: Excitation, model: Model, dt_s: float, duration_s: float,
                        dt_sample_s: float = 1e-6, order: int = 4) -> Simulation:
    """Fixed-step symplectic solution of the undamped Eq. (4): Stormer-Verlet (order 2) or its
    Yoshida triple-jump composition (order 4). ``dt_s`` is rounded down so that an integer
    number of steps fits one sampling interval. Raises ValueError for damped models."""
    if model.damping_tau_s is not None:
        raise ValueError("simulate_symplectic is for undamped runs (model.damping_tau_s = None); "
                         f"got damping_tau_s = {model.damping_tau_s!r}. Use dop853-numba for damped runs")
    if order not in (2, 4):
        raise ValueError(f"symplectic order must be 2 (verlet) or 4 (yoshida4), got {order!r}")
    if not (0 < dt_s and math.isfinite(dt_s)):
        raise ValueError(f"symplectic dt_s must be positive and finite, got {dt_s!r}")
    substeps = max(1, int(math.ceil(dt_sample_s / dt_s - 1e-9)))
    h = dt_sample_s / substeps
    n_t, t_grid = sample_grid(duration_s, dt_sample_s)
    inv_delta, klin_m, sc = chain_params(chain, model)
    coeffs = np.array([1.0]) if order == 2 else np.array([_YOSHIDA_W1, _YOSHIDA_W0, _YOSHIDA_W1])
    n = chain.n_particles
    out_u = np.zeros((n_t, n))
    out_v = np.zeros((n_t, n))
    start = time.perf_counter()
    status, n_rhs = _symplectic_core(inv_delta, klin_m, sc, excitation_params(exc), h, substeps, n_t,
                                     coeffs, out_u, out_v)
    wall = time.perf_counter() - start
    if status == 2:
        raise SimulationError(f"symplectic order {order}: {STATUS_TEXT[BAD_EXCITATION]}")
    if status != 0:
        raise SimulationError(f"symplectic order {order}: non-finite state with h = {h:.3g} s; reduce dt_s")
    name = "verlet" if order == 2 else "yoshida4"
    return Simulation(t=t_grid, u=out_u, v=out_v, u0=actuator_displacement(exc, t_grid),
                      f_wall=wall_force(chain, out_u[:, -1], model), solver=name,
                      rtol=math.nan, atol=math.nan, n_steps=(n_t - 1) * substeps, n_rhs=int(n_rhs),
                      wall_time_s=wall, extra={"dt_s": h})



def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float) -> Simulation:
    """``verlet`` or ``yoshida4`` with the step ``solver.fixed_step_s`` (called by ``integrate.simulate``)."""
    if solver.method not in ("verlet", "yoshida4"):
        raise ValueError(f"symplectic.run: {solver.method!r} is neither 'verlet' nor 'yoshida4'")
    return simulate_symplectic(chain, exc, model, float(solver.fixed_step_s), duration_s,  # type: ignore[arg-type]
                               solver.dt_sample_s, order=2 if solver.method == "verlet" else 4)
