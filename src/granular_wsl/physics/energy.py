"""Energy of the undamped, undriven Eq. (4), written relative to the static state (the same
variables the integrators use, so nothing of size F0 cancels): the conserved quantity the
verification checks hold the integrators to."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .chain import Chain
from .motion import Model


def _hertz_potential(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """G(x) = int_0^x g = 2/5 ((1+x)_+^{5/2} - 1) - x  (dimensionless), continuous at x = -1."""
    xc = np.maximum(x, -1.0)
    with np.errstate(divide="ignore"):
        G = 0.4 * np.expm1(2.5 * np.log1p(xc)) - xc
    return np.where(x < -1.0, G - (x - xc), G)  # beyond the gap: g = -1, G grows like -x


def _spring_potential(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """int_0^x max(s, -1) ds for the one-sided linear end springs (dimensionless)."""
    return np.where(x >= -1.0, 0.5 * x**2, -0.5 - x)


def energy(chain: Chain, model: Model, u: NDArray[np.float64], v: NDArray[np.float64],
           u0: NDArray[np.float64] | float = 0.0) -> NDArray[np.float64]:
    """Energy H(t) in J of Eq. (4) relative to the static state, one value per sample.

    H = sum m v^2/2 + sum_j F0 delta_j G(x_j) + F0 delta_a S(x_a) + F0 delta_e S(x_e), with
    x_j = (u_j - u_{j+1})/delta_j, x_a = (u0 - u_1)/delta_a, x_e = u_N/delta_e, G the integral
    of the dynamic Hertz force g and S that of the clamped spring force. dH/dt = 0 without
    damping and with the actuator at rest (u0 = const); linear contacts use k x^2/2.
    """
    u = np.atleast_2d(u)
    v = np.atleast_2d(v)
    u0 = np.broadcast_to(np.asarray(u0, float), (u.shape[0],))
    kin = 0.5 * chain.mass * np.sum(v**2, axis=1)
    du = u[:, :-1] - u[:, 1:]
    F0 = chain.precompression_N
    if model.contact == "hertz":
        d = chain.delta
        pot = np.sum(F0 * d * _hertz_potential(du / d), axis=1)
        da, de = chain.delta_actuator, chain.delta_wall
        pot += F0 * da * _spring_potential((u0 - u[:, 0]) / da) + F0 * de * _spring_potential(u[:, -1] / de)
    else:
        pot = 0.5 * np.sum(chain.k * du**2, axis=1)
        pot += 0.5 * chain.k_actuator * (u0 - u[:, 0]) ** 2 + 0.5 * chain.k_wall * u[:, -1] ** 2
    return kin + pot

