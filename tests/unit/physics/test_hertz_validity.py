"""Where the model holds: the Hertz contact ellipse of Eq. (2) against the Hertz formulas written
out here (Johnson's relations with K and E, his transcendental equation solved here), the lower
angle bound from it, the static overlap against the radius, and the wave-arrival bound of a
force target against the exact linear response. On the paper's quartz and on steel, other
lengths and forces."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy
from scipy.special import ellipe, ellipk

from granular_wsl.physics import motion
from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.contact import (
    MAX_OVERLAP_RADIUS_FRACTION,
    contact_ellipse_axes,
    hertz_beta,
    hertz_validity_problems,
    min_valid_angle_deg,
    static_overlap,
)
from granular_wsl.physics.excitation import Chirp, GaussianPulse
from granular_wsl.physics.params import Boundary, Material

QUARTZ = Material(2187.0, 7.2e10, 0.17, 9.0e-3, 1.8e-2)
STEEL = Material(7800.0, 2.0e11, 0.30, 9.5e-3, 1.0e-2)
BOUNDARY = Boundary(4.2e7, 1.5e8)


def _johnson_exact(alpha_deg: float, mat: Material, force: float) -> tuple[float, float, float]:
    """(a, b, delta) of two identical cylinders crossed at alpha, by Johnson, Contact Mechanics,
    Sec. 3.9/4.2, in the K/E form: A = (1 - cos a)/(2R), B = (1 + cos a)/(2R);
    B/A = [(a/b)^2 E(e) - K(e)] / [K(e) - E(e)] solved for m = e^2 here (brentq on the printed
    form), then A = 3F (K - E) / (2 pi E* m a^3), b = a sqrt(1 - m), delta = 3 F K / (2 pi E* a)."""
    c = math.cos(math.radians(alpha_deg))
    A, B = (1 - c) / (2 * mat.radius), (1 + c) / (2 * mat.radius)
    estar = mat.youngs_modulus / (2 * (1 - mat.poisson_ratio**2))

    def f(m: float) -> float:
        return (ellipe(m) / (1 - m) - ellipk(m)) / (ellipk(m) - ellipe(m)) - B / A

    m = scipy.optimize.brentq(f, 1e-9, 1 - 1e-15, xtol=1e-300, rtol=1e-15)
    a = (3 * force * (ellipk(m) - ellipe(m)) / (2 * math.pi * estar * m * A)) ** (1 / 3)
    return a, a * math.sqrt(1 - m), 3 * force * ellipk(m) / (2 * math.pi * estar * a)


@pytest.mark.parametrize("mat", [QUARTZ, STEEL], ids=["quartz", "steel"])
@pytest.mark.parametrize("alpha", [2.0, 5.0, 15.0, 40.0, 75.0])
@pytest.mark.parametrize("force", [1.0, 100.0, 3.0e3])
def test_ellipse_axes_match_johnson(mat, alpha, force):
    # the exact eccentricity model solves the same equation as the reference: axes and overlap agree
    # to the root finders' tolerance (both ~1e-15 in m; the axes go as m's cube root)
    a, b, delta = _johnson_exact(alpha, mat, force)
    r1, r2 = contact_ellipse_axes(alpha, mat, force, "exact")
    assert r1 == pytest.approx(a, rel=1e-9) and r2 == pytest.approx(b, rel=1e-9)
    # and Eq. (2)'s beta gives the same overlap through F = beta delta^(3/2) (Eq. 1)
    assert float(static_overlap(hertz_beta(alpha, mat, "exact"), force)) == pytest.approx(delta, rel=1e-9)


@pytest.mark.parametrize("mat", [QUARTZ, STEEL], ids=["quartz", "steel"])
def test_ellipse_of_the_papers_approximation_is_the_one_of_eq2(mat):
    # with the paper's approximate eccentricity, the axes are those Eq. (2) uses: the overlap
    # delta = 3 F K(m) / (2 pi E* r1) equals (F/beta)^(2/3) of that same Eq. (2)
    estar = mat.youngs_modulus / (2 * (1 - mat.poisson_ratio**2))
    for alpha in (1.0, 5.0, 40.0, 89.0):
        r1, r2 = contact_ellipse_axes(alpha, mat, 100.0)
        m = 1 - (r2 / r1) ** 2
        delta = 3 * 100.0 * ellipk(m) / (2 * math.pi * estar * r1)
        assert delta == pytest.approx(float(static_overlap(hertz_beta(alpha, mat), 100.0)), rel=1e-10)


def test_ellipse_at_90_deg_is_the_hertz_circle():
    # sphere on flat (crossed cylinders at 90 deg): a = (3 F R / (4 E*))^(1/3)
    estar = QUARTZ.youngs_modulus / (2 * (1 - QUARTZ.poisson_ratio**2))
    r1, r2 = contact_ellipse_axes(90.0, QUARTZ, 100.0)
    assert r1 == r2 == pytest.approx((3 * 100.0 * QUARTZ.radius / (4 * estar)) ** (1 / 3), rel=1e-14)


@pytest.mark.parametrize("mat, force", [(QUARTZ, 100.0), (QUARTZ, 10.0), (STEEL, 100.0), (STEEL, 1000.0)])
def test_lower_angle_bound_is_where_the_ellipse_fills_the_cylinder(mat, force):
    bound = min_valid_angle_deg(mat, force)
    assert 2 * contact_ellipse_axes(bound, mat, force)[0] == pytest.approx(mat.height, rel=1e-8)
    assert 2 * contact_ellipse_axes(1.01 * bound, mat, force)[0] < mat.height
    assert hertz_validity_problems([90.0, 1.01 * bound], mat, force) == []
    msg = hertz_validity_problems([90.0, 0.99 * bound], mat, force, where="chains.c")
    assert len(msg) == 1 and "chains.c: contact 2" in msg[0] and f"{bound:.3g} deg" in msg[0]


def test_lower_angle_bound_depends_on_material_and_force():
    # r1 ~ F^(1/3) / E*^(1/3): a stiffer material or a weaker force lowers the bound; the paper's
    # chain (5 deg at least) is inside it, the 0.001 deg of the schema is not
    q100 = min_valid_angle_deg(QUARTZ, 100.0)
    assert 1.0 < q100 < 2.0
    assert min_valid_angle_deg(QUARTZ, 10.0) < q100 < min_valid_angle_deg(QUARTZ, 1000.0)
    assert min_valid_angle_deg(Material(2187.0, 7.2e11, 0.17, 9.0e-3, 1.8e-2), 100.0) < q100
    assert hertz_validity_problems([90, 5, 90, 7.5, 90, 15, 90, 40], QUARTZ, 100.0) == []


def test_static_overlap_against_the_radius():
    # F0 = 1e9 N on the paper's cylinders: 0.36 m of overlap on a 9 mm radius
    msg = hertz_validity_problems([90.0, 40.0], QUARTZ, 1e9, where="chains.paper")
    assert "0.357 m" in msg[0] and "39.7 of the radius" in msg[0] and "precompression_N to <=" in msg[0]
    # the largest F0 it names is the limit: just below it the overlap is allowed
    f_max = hertz_beta(90.0, QUARTZ) * (MAX_OVERLAP_RADIUS_FRACTION * QUARTZ.radius) ** 1.5
    assert not any("overlap" in p for p in hertz_validity_problems([90.0, 40.0], QUARTZ, 0.999 * f_max))
    assert any("overlap" in p for p in hertz_validity_problems([90.0, 40.0], QUARTZ, 1.001 * f_max))


# --------------------------------------------------------------------------- reachable drives
def _wall_force(chain, exc, duration_s, dt=1e-6):
    """The exact linear wall force of the damped chain (the lsim of linear_wall_force_per_metre)."""
    n = chain.n_particles
    from granular_wsl.physics.linear import stiffness_matrix

    K = stiffness_matrix(chain)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K / chain.mass, -np.eye(n) / 12.5e-3]])
    B = np.zeros((2 * n, 1))
    B[n, 0] = chain.k_actuator / chain.mass
    C = np.zeros((1, 2 * n))
    C[0, n - 1] = chain.k_wall
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    from granular_wsl.physics.excitation import actuator_displacement

    _, y, _ = scipy.signal.lsim(scipy.signal.StateSpace(A, B, C, np.zeros((1, 1))), actuator_displacement(exc, t), t)
    return t, np.abs(y)


@pytest.mark.parametrize("mat, angles", [
    (QUARTZ, [90, 5, 90, 7.5, 90, 15] + [90, 40] * 7),
    (STEEL, [90.0, 30.0] * 30),
    (STEEL, list(np.random.default_rng(4).uniform(3.0, 90.0, 45))),
], ids=["paper", "steel_61", "steel_random_46"])
def test_arrival_bound_precedes_the_wave(mat, angles):
    # (N-1)/c_max is a lower bound on the arrival: the wall force first reaches 1 % of its peak
    # later (measured: 1.04x the bound on the uniform steel dimer, 1.35-1.53x on the others), and
    # before 0.9x the bound it is below 1e-5 of its peak (the precursor of a discrete chain, an
    # Airy-like front some N^(1/3) particles wide; 1.4e-6 at most here), for an abrupt start at t = 0
    chain = build_chain("c", angles, mat, 100.0, BOUNDARY)
    exc = Chirp(1.0, 5e3, 3e4, sweep_s=4e-3, taper_s=0.0)
    travel = (chain.n_particles - 1) / motion.max_group_velocity(chain)
    t, f = _wall_force(chain, exc, 3 * travel)
    assert t[np.argmax(f > 1e-2 * f.max())] >= travel
    assert f[t < 0.9 * travel].max() < 1e-5 * f.max()
    assert motion.wave_arrival_time_s(chain, exc) == pytest.approx(travel)


def test_force_target_refused_when_the_wave_cannot_arrive():
    # 0.55 N on a 196-particle chain in a 2 ms record: today's gain would be ~0 (amplitude 3.4e4 m)
    chain = build_chain("long", [90.0, 40.0] * 97 + [90.0], QUARTZ, 100.0, BOUNDARY)
    exc = Chirp(1.0, 5e3, 3e4, sweep_s=2e-3)
    assert motion.wave_arrival_time_s(chain, exc) > 2e-3
    with pytest.raises(ValueError, match=r"max_force_N: .* the record is 0.002 s and the wave needs at least"):
        motion.linear_wall_force_per_metre(chain, exc, motion.Model(), 2e-3)
    # a record long enough: a finite gain of the order of the paper chain's
    long = motion.linear_wall_force_per_metre(chain, Chirp(1.0, 5e3, 3e4, sweep_s=8e-3), motion.Model(), 8e-3)
    assert 1e6 < long < 1e9


def test_pulse_reference_time_is_its_envelope_peak():
    chain = build_chain("c", [90.0, 40.0] * 10, STEEL, 50.0, BOUNDARY)
    pulse = GaussianPulse(1.0, 1.5e4, fwhm_s=5e-4)
    assert motion.wave_arrival_time_s(chain, pulse) == pytest.approx(
        2 * 5e-4 + (chain.n_particles - 1) / motion.max_group_velocity(chain))
