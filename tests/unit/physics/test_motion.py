"""The right-hand side of Eq. (4) (physics.motion) against Eq. (5) and the end springs of
Eqs. (6a)/(6b), written out here: the Hertz model must linearise to the linear one."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.physics import motion
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.linear import stiffness_matrix


@pytest.fixture(scope="module")
def still():
    return GaussianPulse(amplitude_m=0.0, f_center_hz=1e4)  # u0 = 0


def test_hertz_rhs_linearises_to_eq5(paper_chain, still):
    # at |x| ~ 1e-6 the Hertz forces equal the linear springs k_j (u_j - u_{j+1}) and the end
    # springs k_a, k_e to relative order 1e-6: the static overlaps of contacts and ends are right
    n = paper_chain.n_particles
    rng = np.random.default_rng(3)
    u = rng.normal(0, 1e-6 * paper_chain.delta.min(), n)
    y = np.r_[u, np.zeros(n)]
    model = motion.Model("hertz", None)
    acc = motion.make_rhs(paper_chain, still, model)(0.0, y)[n:]
    K = stiffness_matrix(paper_chain)
    np.testing.assert_allclose(acc, -K @ u / paper_chain.mass, rtol=1e-4, atol=1e-5 * np.abs(K @ u).max() / paper_chain.mass)


def test_end_springs_and_damping_written_out(paper_chain, still):
    # only the last particle displaced by e: m a_N = -(k_e + k_{N-1}) e; only the first: the
    # actuator spring k_a; a velocity v alone gives a = -v / tau (damping opposes motion)
    n = paper_chain.n_particles
    m, k = paper_chain.mass, paper_chain.k
    for contact in ("hertz", "linear"):
        rhs = motion.make_rhs(paper_chain, still, motion.Model(contact, 12.5e-3))
        e = 1e-7 * paper_chain.delta_wall
        y = np.zeros(2 * n)
        y[n - 1] = e
        a = rhs(0.0, y)[n:]
        assert a[-1] == pytest.approx(-(paper_chain.k_wall + k[-1]) * e / m, rel=1e-5), contact
        y = np.zeros(2 * n)
        y[0] = e
        assert rhs(0.0, y)[n] == pytest.approx(-(paper_chain.k_actuator + k[0]) * e / m, rel=1e-5), contact
        y = np.zeros(2 * n)
        y[n + 4] = 1e-3
        assert rhs(0.0, y)[n + 4] == pytest.approx(-1e-3 / 12.5e-3, rel=1e-12), contact
    # the wall force reads the same spring: F_wall = k_e u_N near the static state
    np.testing.assert_allclose(motion.wall_force(paper_chain, np.array([e]), motion.Model("hertz")),
                               paper_chain.k_wall * e, rtol=1e-9)
