"""The linear algebra of the compiled Radau IIA (``integrate.radau``): the tangent stiffness of
Eq. (4) and the reduced tridiagonal solves of its Newton systems.

What is not SciPy's is the linear algebra. Every linear system of the method has the matrix
M I - J with M = mu/h (mu real or complex) and the analytic Jacobian of Eq. (4),

    J = [[0, I], [-K_t(u)/m, -I/tau]],

K_t the tangent stiffness (``physics.motion.tangent_stiffness``: tridiagonal, a weighted graph
Laplacian plus the end springs, positive semi-definite). Eliminating the velocity block,

    (M I - J) [z_u; z_v] = [r_u; r_v]   <=>   (K_t/m + M (M + 1/tau) I) z_u = r_v + (M + 1/tau) r_u,
                                              z_v = M z_u - r_u,

a tridiagonal system solved by Thomas' algorithm in O(N) instead of a dense LU in O(N^3). It
needs no pivoting: for real M > 0 the matrix is strictly diagonally dominant; for complex M
every pivot has an imaginary part of the sign of Im(M (M + 1/tau)) and at least its size (each
elimination step adds b^2 Im(p)/|p|^2 of that sign), so no pivot can vanish.
"""
from __future__ import annotations

import math

import numba as nb

from .compiled import P_F0M, P_HERTZ, P_INVDA, P_INVDE, P_KAM, P_KEM


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def tangent(u, u0, inv_delta, klin_m, sc, kd, ko):
    """K_t(u)/m of Eq. (4): diagonal ``kd`` (N), off-diagonal ``ko`` (N-1), 1/s^2."""
    n = u.size
    nc = n - 1
    for i in range(n):
        kd[i] = 0.0
    if sc[P_HERTZ] != 0.0:
        F0m = sc[P_F0M]
        for j in range(nc):
            x = (u[j] - u[j + 1]) * inv_delta[j]
            c = 1.5 * F0m * inv_delta[j] * math.sqrt(1.0 + x) if x > -1.0 else 0.0
            kd[j] += c
            kd[j + 1] += c
            ko[j] = -c
        if (u0 - u[0]) * sc[P_INVDA] > -1.0:
            kd[0] += F0m * sc[P_INVDA]
        if u[nc] * sc[P_INVDE] > -1.0:
            kd[nc] += F0m * sc[P_INVDE]
    else:
        for j in range(nc):
            kd[j] += klin_m[j]
            kd[j + 1] += klin_m[j]
            ko[j] = -klin_m[j]
        kd[0] += sc[P_KAM]
        kd[nc] += sc[P_KEM]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def thomas_factor(kd, ko, M, damp, piv, low):
    """Thomas factorisation of K_t/m + M (M + damp) I (real or complex M): pivots and multipliers."""
    c = M * (M + damp)
    piv[0] = kd[0] + c
    for i in range(1, kd.size):
        low[i] = ko[i - 1] / piv[i - 1]
        piv[i] = kd[i] + c - low[i] * ko[i - 1]


@nb.njit(cache=True, error_model="numpy", fastmath={"contract"})
def thomas_solve(ko, M, damp, piv, low, r, z, w):
    """z = (M I - J)^{-1} r for r = [r_u, r_v] via the reduced tridiagonal system (module doc)."""
    n = piv.size
    for i in range(n):
        w[i] = r[n + i] + (M + damp) * r[i]
    for i in range(1, n):
        w[i] -= low[i] * w[i - 1]
    z[n - 1] = w[n - 1] / piv[n - 1]
    for i in range(n - 2, -1, -1):
        z[i] = (w[i] - ko[i] * z[i + 1]) / piv[i]
    for i in range(n):
        z[n + i] = M * z[i] - r[i]
