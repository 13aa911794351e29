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


# ----------------------------------------------------------------------------------------------
# Contact forces and particle positions
# ----------------------------------------------------------------------------------------------
def _steel_chain():
    from granular_wsl.physics.chain import ChainFactory
    from granular_wsl.physics.params import Boundary, Material

    steel = Material(7850.0, 2.0e11, 0.29, 9.5e-3, 19.0e-3)  # another material, length and F0
    return ChainFactory(steel, 20.0, Boundary(4e7, 4e8)).chain([90.0, 30.0, 60.0] * 3), steel


@pytest.mark.parametrize("contact", ["hertz", "linear"])
def test_contact_forces_balance_the_accelerations_of_the_interior_particles(contact, still):
    # Newton for particle i (undamped, actuator at rest): m u_i'' = f_{i-1} - f_i, with the
    # accelerations of make_rhs; at compressions up to 3 % of the overlaps and, for Hertz, one
    # contact opened (its force -F0: the total F_j is zero)
    chain, _ = _steel_chain()
    n = chain.n_particles
    rng = np.random.default_rng(5)
    u = rng.normal(0, 0.03 * chain.delta.min(), n)
    u[4] = u[5] - 1.5 * chain.delta[4]  # contact 5 (particles 5, 6) pulled open
    model = motion.Model(contact, None)
    acc = motion.make_rhs(chain, still, model)(0.0, np.r_[u, np.zeros(n)])[n:]
    f = motion.contact_forces(chain, u[None, :], model)[0]
    np.testing.assert_allclose(chain.mass * acc[1:-1], f[:-1] - f[1:], rtol=1e-12, atol=1e-12 * chain.precompression_N)
    if contact == "hertz":
        assert f[4] == -chain.precompression_N
        # the Hertz law itself, written out: beta_j [delta_j + u_j - u_{j+1}]_+^{3/2} - F0
        total = chain.beta * np.maximum(chain.delta + u[:-1] - u[1:], 0.0) ** 1.5
        np.testing.assert_allclose(f, total - chain.precompression_N, rtol=1e-9, atol=1e-9 * chain.precompression_N)
    else:
        np.testing.assert_allclose(f, chain.k * (u[:-1] - u[1:]), rtol=1e-15)


def test_contact_forces_refuse_a_subset_of_particles():
    chain, _ = _steel_chain()
    with pytest.raises(ValueError, match="every particle"):
        motion.contact_forces(chain, np.zeros((3, chain.n_particles - 2)), motion.Model())


def test_particle_positions_are_the_precompressed_spacings_plus_the_displacements():
    chain, steel = _steel_chain()
    from granular_wsl.physics.contact import static_overlap

    spacing = motion.static_spacing(chain, steel.radius)
    np.testing.assert_allclose(spacing, 2 * steel.radius - static_overlap(chain.beta, 20.0), rtol=1e-15)
    assert np.all(spacing < 2 * steel.radius) and np.all(spacing > 1.99 * steel.radius)  # overlaps ~ um
    u = np.zeros((2, chain.n_particles))
    u[1, 3] = 1e-7
    x = motion.particle_positions(chain, steel.radius, u)
    assert x[0, 0] == 0.0 and np.allclose(np.diff(x[0]), spacing, rtol=1e-15)
    assert x[1, 3] - x[0, 3] == pytest.approx(1e-7, rel=1e-9)
    with pytest.raises(ValueError, match="radius_m"):
        motion.static_spacing(chain, -1.0)


def test_a_simulation_gives_its_contact_forces_and_positions():
    # a steel chain driven hard enough that the forces are far from linear: the Simulation's
    # contact forces are the physics function's on its u; a run storing one particle refuses
    from granular_wsl import integrate
    from granular_wsl.physics.excitation import Chirp

    chain, steel = _steel_chain()
    model = motion.Model("hertz", 5e-3)
    exc = Chirp(2e-7, 5e3, 40e3, 1.5e-3, 0.2e-3)
    sim = integrate.simulate(chain, exc, model, integrate.Solver(max_rel_error=None), 2e-3)
    f = sim.contact_forces(chain, model)
    assert f.shape == (sim.t.size, chain.n_particles - 1)
    np.testing.assert_array_equal(f, motion.contact_forces(chain, sim.u, model))
    assert np.abs(f).max() > 1e-3 * chain.precompression_N
    np.testing.assert_array_equal(sim.positions(chain, steel.radius), motion.particle_positions(chain, steel.radius, sim.u))
    one = integrate.simulate(chain, exc, model, integrate.Solver(max_rel_error=None), 2e-3,
                             save=integrate.Save(particles=(0,)))
    with pytest.raises(ValueError, match="Save"):
        one.contact_forces(chain, model)
