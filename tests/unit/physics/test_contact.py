"""Contact law, Eq. (2): limits, continuity, monotonicity, the stiffness formula, bad input."""
import math

import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from granular_wsl.physics.contact import (
    axis_ratio,
    contact_law_table,
    curvature_ratio,
    eccentricity_parameter,
    hertz_beta,
    hertz_beta_sphere,
    linear_stiffness,
    static_overlap,
)
from granular_wsl.physics.params import Material


def test_beta_at_90_is_hertz_sphere_value(material):
    # docs/paper_notes.md 4: the 0/0 form of Eq. (2) has the sphere limit 2E sqrt(R) / (3 (1 - nu^2))
    expected = 2 * material.youngs_modulus * math.sqrt(material.radius) / (3 * (1 - material.poisson_ratio**2))
    assert hertz_beta(90.0, material) == pytest.approx(expected, rel=1e-14)
    assert hertz_beta(90.0, material, "exact") == pytest.approx(expected, rel=1e-14)
    assert hertz_beta_sphere(material) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("model", ["approx", "exact"])
def test_beta_continuous_near_90(material, model):
    # alpha and 180 - alpha are the same contact, so beta is stationary at 90 deg:
    # beta(90 - d) - beta(90) = c d^2. Check the quadratic law where it is above roundoff, and
    # that nothing jumps or loses digits closer in (89.999999999 deg).
    b90 = hertz_beta(90.0, material, model)
    c = [(hertz_beta(90.0 - d, material, model) - b90) / d**2 for d in (1e-2, 3e-2, 1e-1)]
    assert c[0] == pytest.approx(c[1], rel=1e-2) and c[1] == pytest.approx(c[2], rel=2e-2)
    for d in (1e-9, 1e-7, 1e-5, 1e-3):
        diff = hertz_beta(90.0 - d, material, model) - b90
        assert abs(diff) <= 1.5 * abs(c[0]) * d**2 + 8 * np.finfo(float).eps * b90


def test_beta_matches_naive_formula_away_from_90(material):
    # The Carlson form equals Eq. (2) as printed (with r2/r1 read per docs/paper_notes.md 2) where the
    # printed form is well conditioned.
    for a in (5.0, 15.0, 40.0, 70.0):
        c = math.cos(math.radians(a))
        r21 = ((1 + c) / (1 - c)) ** (-2 / 3)
        m = 1 - r21**2
        K, E = ellipk(m), ellipe(m)
        brace = 4 / (math.pi * m) * math.sqrt((E / r21**2 - K) * (K - E))
        naive = material.hertz_prefactor * math.sqrt(material.radius / math.sin(math.radians(a))) \
            * (2 / math.pi * K) ** -1.5 * math.sqrt(brace)
        assert hertz_beta(a, material) == pytest.approx(naive, rel=1e-10)


@pytest.mark.parametrize("model", ["approx", "exact"])
def test_beta_monotonic_decreasing(material, model):
    alphas = np.linspace(0.5, 90, 400)
    beta = np.array([hertz_beta(a, material, model) for a in alphas])
    assert np.all(np.diff(beta) < 0)


def test_exact_eccentricity_solves_johnson(material):
    for a in (2.0, 10.0, 40.0, 80.0):
        m = eccentricity_parameter(a, "exact")
        K, E = ellipk(m), ellipe(m)
        lhs = (E / (1 - m) - K) / (K - E)
        assert lhs == pytest.approx(curvature_ratio(a), rel=1e-9)
        assert axis_ratio(a, "exact") >= 1.0


def test_exact_and_approx_differ_by_a_few_percent_at_small_angles(material):
    t = contact_law_table([5.0, 40.0, 89.0], material, 100.0)
    # the approximation is within 10 % (5 deg: -8.6 %) and vanishes toward 90 deg
    assert abs(t["beta_rel_diff"][0]) < 0.10
    assert abs(t["beta_rel_diff"][2]) < abs(t["beta_rel_diff"][1]) < abs(t["beta_rel_diff"][0])


def test_linear_stiffness_is_derivative_of_hertz_law(material):
    beta = hertz_beta(40.0, material)
    F0 = 100.0
    delta = static_overlap(beta, F0)
    assert beta * delta**1.5 == pytest.approx(F0, rel=1e-13)
    h = 1e-6 * delta
    k_num = beta * ((delta + h) ** 1.5 - (delta - h) ** 1.5) / (2 * h)
    assert linear_stiffness(beta, F0) == pytest.approx(k_num, rel=1e-9)
    # docs/paper_notes.md 1: the printed 3/2 beta^(1/2) F0^(1/3) is a different number
    assert abs(1.5 * beta**0.5 * F0 ** (1 / 3) / linear_stiffness(beta, F0) - 1) > 0.5


@pytest.mark.parametrize("bad", [0.0, -1.0, 5e-4, 90.0001, 180.0, float("nan"), float("inf")])
def test_bad_angles_raise(material, bad):
    with pytest.raises(ValueError, match=r"\[0.001, 90\]"):
        hertz_beta(bad, material)


@pytest.mark.parametrize("model", ["approx", "exact"])
def test_beta_is_finite_down_to_the_smallest_accepted_angle(material, model):
    # below ~9.2e-5 deg the eccentricity parameter rounds to 1 and Eq. (2) is NaN; the accepted
    # range starts ten times higher, and beta grows monotonically towards the line contact there
    from granular_wsl.physics.contact import MIN_ANGLE_DEG

    angles = np.geomspace(MIN_ANGLE_DEG, 1.0, 13)
    beta = np.array([hertz_beta(a, material, model) for a in angles])
    assert np.all(np.isfinite(beta)) and np.all(np.diff(beta) < 0)


def test_bad_material_raises():
    with pytest.raises(ValueError, match="poisson_ratio"):
        Material(2187, 7.2e10, 0.5, 9e-3, 18e-3)
    with pytest.raises(ValueError, match="density"):
        Material(-1, 7.2e10, 0.17, 9e-3, 18e-3)


def test_contact_law_table_is_finite_and_physical(material):
    # every column of results/tables/contact_law.csv: finite, an ellipse (0 <= e < 1, r1/r2 >= 1),
    # and the paper's approximate ratio r2/r1 = (B/A)^(-2/3) close to Johnson's exact one
    # (a flipped ratio leaves beta unchanged but makes e imaginary: NaN here)
    alphas = np.r_[np.linspace(0.5, 90.0, 60), 5.0, 7.5, 15.0, 40.0]
    tab = contact_law_table(alphas, material, 100.0)
    for name, col in tab.items():
        assert np.all(np.isfinite(col)), name
    for tag in ("approx", "exact"):
        e = tab[f"eccentricity_{tag}"]
        assert np.all((e >= 0) & (e < 1)), tag
        assert np.all(tab[f"axis_ratio_{tag}"] >= 1.0), tag
        np.testing.assert_allclose(tab[f"axis_ratio_{tag}"], 1 / np.sqrt(1 - e**2), rtol=1e-9)  # 1 - e^2 ~ 5e-7 at 0.5 deg
    # the approximation r1/r2 = (B/A)^(2/3) against the exact root: it overestimates the
    # elongation, by < 10 % from 20 deg up (by 38 % at 5 deg, 135 % at 0.5 deg)
    ba = np.array([curvature_ratio(a) for a in alphas])
    np.testing.assert_allclose(tab["axis_ratio_approx"], ba ** (2 / 3), rtol=1e-10)
    over = tab["axis_ratio_approx"] / tab["axis_ratio_exact"] - 1
    assert np.all(over >= -1e-12) and np.all(over[alphas >= 20.0] < 0.1)
    assert np.all(np.diff(tab["eccentricity_exact"][:60]) <= 0)  # rounder as alpha -> 90 deg
