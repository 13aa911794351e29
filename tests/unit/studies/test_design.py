"""Inverse design of contact angles (granular_wsl.design): monotonicity, round trips, targets."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.physics.contact import hertz_beta
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import (
    DesignSpec,
    achieved_band_edges,
    angle_for_stiffness,
    band_edge_profile,
    design_angles,
    design_chain,
    in_band_cells,
    round_angles,
    stiffness_for_band_edge,
    stiffness_of_angle,
)

MAT = Material(density=2187.0, youngs_modulus=7.2e10, poisson_ratio=0.17, radius=9e-3, height=18e-3)
BND = Boundary(k_actuator=4.2e7, k_wall=1.5e8)
F0 = 100.0


@pytest.mark.parametrize("model", ["approx", "exact"])
def test_beta_strictly_decreasing_on_0_90(model: str) -> None:
    """The inversion is well posed only if beta(alpha) is strictly monotonic on (0, 90]."""
    a = np.concatenate([np.geomspace(1e-3, 1.0, 60, endpoint=False), np.linspace(1.0, 90.0, 400)])
    b = np.array([hertz_beta(x, MAT, model) for x in a])
    assert np.all(np.diff(b) < 0)


def test_paper_stiffnesses() -> None:
    """k(90), k(40), k(5) of the paper's chain (brief: 1.95e7, 2.39e7, 6.97e7 N/m, 3 digits)."""
    for a, k in [(90.0, 1.95e7), (40.0, 2.39e7), (5.0, 6.97e7)]:
        assert stiffness_of_angle(a, MAT, F0) == pytest.approx(k, rel=3e-3)


@pytest.mark.parametrize("model", ["approx", "exact"])
def test_round_trip_angles_k_angles(model: str) -> None:
    rng = np.random.default_rng(4)
    for a in np.concatenate([rng.uniform(0.3, 89.9, 12), [90.0, 0.3, 45.0]]):
        k = stiffness_of_angle(a, MAT, F0, model)
        assert angle_for_stiffness(k, MAT, F0, model) == pytest.approx(a, abs=1e-9)


def test_stiffness_below_90deg_unreachable() -> None:
    k90 = stiffness_of_angle(90.0, MAT, F0)
    with pytest.raises(ValueError, match="below k\\(90 deg\\)"):
        angle_for_stiffness(0.9 * k90, MAT, F0)


def test_design_realises_target_band_edge() -> None:
    """Unrounded design: Eq. (6) f_b of every unit cell equals the target profile."""
    for graded in ("even", "odd"):
        spec = DesignSpec("t", "quadratic", 20e3, 15e3, f_b_mid_hz=16e3, graded_contacts=graded)
        chain = design_chain(spec, MAT, F0, BND)
        got = achieved_band_edges(chain)["f_b_hz"]
        np.testing.assert_allclose(got, spec.target_f_b_hz(), rtol=1e-10)
        soft = np.setdiff1d(np.arange(20), spec.graded_index)
        assert np.all(chain.angles_deg[soft] == 90.0)


@pytest.mark.parametrize("graded", ["even", "odd"])
def test_designed_chain_against_an_independent_construction(graded: str) -> None:
    """The designed chain's stiffnesses from the formulas, not from design.py: graded contact
    of cell c carries k_h = m (2 pi f_b,c)^2 / 2 (Eq. 6 inverted, f_b on the straight line from
    19 to 16 kHz), soft contacts the Hertz sphere value k(90) = 3/2 beta90^(2/3) F0^(1/3) with
    beta90 = 2E sqrt(R) / (3 (1 - nu^2)); rounding to 0.3 deg moves k by the slope of k(alpha)."""
    m = MAT.density * np.pi * MAT.radius**2 * MAT.height
    f_b = 19e3 + (16e3 - 19e3) * np.arange(10) / 9
    k_h = m * (2 * np.pi * f_b) ** 2 / 2
    beta90 = 2 * MAT.youngs_modulus * np.sqrt(MAT.radius) / (3 * (1 - MAT.poisson_ratio**2))
    k90 = 1.5 * beta90 ** (2 / 3) * F0 ** (1 / 3)
    hard = np.arange(1 if graded == "even" else 0, 20, 2)
    soft = np.setdiff1d(np.arange(20), hard)
    exact = design_chain(DesignSpec("t", "linear", 19e3, 16e3, graded_contacts=graded), MAT, F0, BND)
    np.testing.assert_allclose(exact.k[hard], k_h, rtol=1e-9)
    np.testing.assert_allclose(exact.k[soft], k90, rtol=1e-12)
    assert exact.mass == pytest.approx(m, rel=1e-15) and exact.precompression_N == F0
    rounded = design_chain(DesignSpec("t", "linear", 19e3, 16e3, graded_contacts=graded,
                                      angle_resolution_deg=0.3), MAT, F0, BND)
    steps = rounded.angles_deg[hard] / 0.3
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.all(np.abs(rounded.angles_deg[hard] - exact.angles_deg[hard]) <= 0.15 + 1e-9)
    # |dk/dalpha| * 0.15 deg bounds the stiffness error of the rounding (a few per cent here)
    dk = [abs(stiffness_of_angle(a + 1e-3, MAT, F0) - stiffness_of_angle(a - 1e-3, MAT, F0)) / 2e-3
          for a in exact.angles_deg[hard]]
    assert np.all(np.abs(rounded.k[hard] - k_h) <= 0.16 * np.array(dk))


def test_rounding_grid_and_error_bound() -> None:
    rng = np.random.default_rng(1)
    a = rng.uniform(0.2, 90.0, 200)
    for res in (0.3, 2.5):
        r = round_angles(a, res)
        assert np.allclose(r / res, np.round(r / res), atol=1e-9)
        inside = a >= res / 2
        assert np.max(np.abs(r - a)[inside]) <= res / 2 + 1e-9
        assert r.min() >= res and r.max() <= 90.0


def test_profiles() -> None:
    q = band_edge_profile("quadratic", 11, 20e3, 15e3, 16e3)
    assert (q[0], q[5], q[-1]) == pytest.approx((20e3, 16e3, 15e3))
    assert np.allclose(np.diff(q, 3), 0.0, atol=1e-6)  # exactly a parabola
    lin = band_edge_profile("linear", 10, 19e3, 16e3)
    assert np.allclose(np.diff(lin), -1e3 / 3)
    with pytest.raises(ValueError, match="only for profile 'quadratic'"):
        band_edge_profile("linear", 10, 19e3, 16e3, 17e3)


def test_band_edge_inverse_of_eq6() -> None:
    k = stiffness_for_band_edge(18e3, MAT.mass)
    assert np.sqrt(2 * k / MAT.mass) / (2 * np.pi) == pytest.approx(18e3, rel=1e-14)


def test_in_band_cells() -> None:
    """f_b decreasing 19 -> 16.3 kHz (0.3 kHz per cell): 18 kHz is in band from cell 5 on."""
    chain = design_chain(DesignSpec("t", "linear", 19e3, 16.3e3), MAT, F0, BND)
    e = achieved_band_edges(chain)
    expect = np.flatnonzero((e["f_b_hz"] <= 18e3) & (e["f_c_hz"] >= 18e3)) + 1
    np.testing.assert_array_equal(in_band_cells(chain, 18e3), expect)
    assert in_band_cells(chain, 18e3)[0] == 5  # f_b(cell 4) = 18.1 kHz, f_b(cell 5) = 17.8 kHz


def test_resolve_design_inherits_and_overrides() -> None:
    from granular_wsl.pipeline.design_config import resolve_design

    designs = {"lin": {"profile": "linear", "f_b_start_hz": 20e3, "f_b_end_hz": 19e3, "graded_contacts": "odd",
                       "search": {"graded_contacts": ["odd"]}, "description": "parent"},
               "lin_r": {"based_on": "lin", "angle_resolution_deg": 2.5}}
    r = resolve_design(designs, "lin_r")
    assert r == {"angle_resolution_deg": 2.5, "profile": "linear", "f_b_start_hz": 20e3,
                 "f_b_end_hz": 19e3, "graded_contacts": "odd"}
    with pytest.raises(ValueError, match="cycle"):
        resolve_design({"a": {"based_on": "b"}, "b": {"based_on": "a"}}, "a")


def test_coarse_rounding_flattens_a_small_angle_gradient() -> None:
    """The linear design's graded angles span 4.0-4.8 deg: a 2.5 deg grid maps them all to 5 deg
    (no gradient left), while 0.3 deg keeps a monotonic staircase."""
    spec = DesignSpec("t", "linear", 20e3, 19e3, graded_contacts="odd")
    exact = design_angles(spec, MAT, F0, rounded=False)[spec.graded_index]
    assert 4.0 < exact.min() and exact.max() < 4.9
    assert np.all(round_angles(exact, 2.5) == 5.0)
    r03 = round_angles(exact, 0.3)
    assert np.all(np.diff(r03) >= 0) and np.unique(r03).size >= 3


def test_band_edge_gradient_of_linear_design() -> None:
    from granular_wsl.studies.design import band_edge_gradient

    chain = design_chain(DesignSpec("t", "linear", 20e3, 17.3e3), MAT, F0, BND)
    assert band_edge_gradient(chain, 1, 21) == pytest.approx(300.0, rel=1e-9)  # 2.7 kHz over 9 steps
    assert band_edge_gradient(chain, 10, 21) == pytest.approx(300.0, rel=1e-9)


def test_remembered_roots_equal_fresh_ones_and_errors_name_the_cell() -> None:
    """design_angles remembers each target stiffness's root (a grid search reuses them): the angles
    equal those of a fresh angle_for_stiffness bit for bit, and an unreachable target still names
    the design, its cell and its contact."""
    spec = DesignSpec("t", "linear", 21e3, 17e3, graded_contacts="odd", angle_resolution_deg=None)
    fresh = np.full(spec.n_contacts, 90.0)
    for j, k in zip(spec.graded_index, stiffness_for_band_edge(spec.target_f_b_hz(), MAT.mass)):
        fresh[j] = angle_for_stiffness(k, MAT, F0)
    for _ in range(2):  # the second call takes the remembered roots
        assert np.array_equal(design_angles(spec, MAT, F0, rounded=False), fresh)
    unreachable = DesignSpec("too_stiff", "linear", 21e3, 2e6, graded_contacts="odd")
    with pytest.raises(ValueError, match=r"designs\.too_stiff cell 3 \(contact 5\): got k = .*Fix: lower the target"):
        design_angles(unreachable, MAT, F0)
