"""Robust Fig. 5 design (granular_wsl.studies.robust_design): the closed-form response and the
tabulated pulse equal the quadratures of analysis.bloch, the gradients equal the sensitivity
table and finite differences, the first-order variance equals a Monte Carlo where the response
is linear, and the selected design is the brute-force Monte Carlo optimum of its candidates."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from helpers.fig5_fits import FITTED

from granular_wsl.analysis import bloch
from granular_wsl.analysis.sensitivity import angle_gradients, sensitivity_table
from granular_wsl.physics.excitation import actuator_displacement
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary
from granular_wsl.pipeline.design_config import resolve_design
from granular_wsl.studies.design import (
    DesignSpec,
    design_angles,
    round_angles,
)
from granular_wsl.studies.robust_design import (
    ChainSetup,
    Claim,
    RobustDesignSettings,
    RobustScreen,
    bo_pair,
    chain_metrics,
    chain_metrics_stack,
    fit_row,
    mean_particle_energy,
    monte_carlo,
    objective_table,
    pair_gradients,
    pair_gradients_stack,
    paired_gain,
    refine_rows,
    robust_design_study,
    sample_mismatch,
    select_robust,
    setting_variance,
)
from granular_wsl.studies.angle_errors import fold_angle, uniform_errors


def _setting_errors(n_contacts, resolution_deg, n_samples, seed):
    """The robust design's setting errors: uniform in +-r/2, one block from SeedSequence(seed)."""
    return uniform_errors(0.5 * resolution_deg, n_contacts, np.random.SeedSequence(seed), n_samples)


@pytest.fixture(scope="module")
def claims():
    return pd.read_csv("data_ref/fig5_claims.csv", comment="#").set_index("design")


def _family(config, material, name):
    d = resolve_design(config["designs"], name)
    search = {"fwhm_s": 8.2e-4, "duration_s": 0.03, "fraction": 0.9, **d["search"]}
    setup = ChainSetup.from_search(search, material, config["precompression_N"], Boundary.from_config(config["boundary"]),
                                   config["damping_tau_s"], config["contact_law"]["eccentricity"])
    fitted = {**d, **FITTED[name]}  # the current fit (rule design_fit), pinned in tests/helpers/fig5_fits.py
    base = DesignSpec.from_config(name, {k: v for k, v in fitted.items() if k != "angle_resolution_deg"})
    return base, setup


@pytest.fixture(scope="module")
def quadratic(config, material):
    base, setup = _family(config, material, "quadratic")
    ch = setup.chain(design_angles(base, setup.material, setup.precompression_N, setup.model))
    return base, setup, ch


def test_closed_form_mean_energy_equals_the_sampled_modal_response(quadratic, config):
    # the time average of bloch.particle_energy on a 0.5 us grid (trapezoid) over 5 ms after the
    # pulse: the sampled mean differs from the integral by O(dt^2 f^2) ~ 1e-4 of the total
    _, setup, ch = quadratic
    exc = setup.excitation
    t1 = exc.end_s + 5e-3
    t = np.arange(exc.end_s, t1 + 2.5e-7, 5e-7)
    u, v = bloch.modal_response(ch, exc, config["damping_tau_s"], t)
    e = bloch.particle_energy(ch, u, v)
    sampled = np.trapezoid(e, t, axis=0) / (t[-1] - t[0])
    closed = mean_particle_energy(ch, exc, config["damping_tau_s"], exc.end_s, t[-1])
    assert np.max(np.abs(closed - sampled)) < 1e-4 * sampled.sum()
    tab = mean_particle_energy(ch, exc, config["damping_tau_s"], exc.end_s, t[-1], pulse=setup.pulse)
    assert np.max(np.abs(tab - closed)) < 1e-5 * closed.sum()  # the 20 Hz tabulation: ~(20/300)^4


def test_pulse_transform_equals_the_quadratures(quadratic, config):
    _, setup, _ = quadratic
    exc, pt = setup.excitation, setup.pulse
    f = np.linspace(500.0, 40000.0, 97)
    ref = bloch.drive_spectrum(exc, f)
    assert np.max(np.abs(pt.drive(f) - ref)) < 1e-5 * ref.max()
    s = np.arange(0.0, exc.end_s + 5e-7, 1e-6)
    w = 2 * np.pi * f
    g = np.trapezoid(np.exp(np.outer(pt.gamma - 1j * w, s)) * actuator_displacement(exc, s), s, axis=1)
    assert np.max(np.abs(pt.forcing(w) - g)) < 1e-5 * np.abs(g).max()
    with pytest.raises(ValueError, match="beyond the tabulated"):
        pt.drive(np.array([2 * pt.f_max_hz]))


def test_pair_and_gradients_equal_bloch_and_the_sensitivity_table(quadratic):
    _, setup, ch = quadratic
    modes = eigenmodes(ch)
    bo = bloch.bo_from_modes(ch, setup.excitation, modes)
    lo, hi, T = bo_pair(ch, modes, setup.pulse)
    assert (lo, hi) == (bo.mode_low, bo.mode_high) and T == pytest.approx(bo.period_s, rel=1e-12)
    table = sensitivity_table(ch, setup.material, setup.model, bo_excitation=setup.excitation)
    _, _, ref = angle_gradients(table, ["bo_period_s", "bo_low_centre_particle", "bo_high_centre_particle"])
    g = pair_gradients(ch, setup, lo, hi, modes)
    np.testing.assert_allclose(g, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    # and a central difference on contact 3 (a graded 3 deg contact), h = 1e-4 deg: O(h^2) ~ 1e-8
    h, j = 1e-4, 2
    per = []
    for sgn in (1, -1):
        a = ch.angles_deg.copy()
        a[j] += sgn * h
        per.append(chain_metrics(setup.chain(a), setup)["bo_period_s"])
    assert (per[0] - per[1]) / (2 * h) == pytest.approx(g[0, j], rel=1e-5)


def test_first_order_variance_matches_the_monte_carlo_in_the_linear_range(quadratic):
    # r = 0.05 deg: errors +-0.025 deg on 3-5 deg contacts, where T_B is linear in the angles; the MC
    # std of 400 chains carries a standard error of ~3.5 %, so 3 standard errors (plus 2 % for the
    # curvature) bound the difference
    _, setup, ch = quadratic
    r = 0.05
    met = chain_metrics(ch, setup)
    var = setting_variance(ch, setup, r, met)
    mc = monte_carlo(ch.angles_deg, _setting_errors(ch.angles_deg.size, r, 400, 3), setup)
    assert mc["bo_pair_changed"].sum() == 0
    for q, v in (("bo_period_s", "var_bo_period_s2"), ("bo_high_centre_particle", "var_bo_high_centre")):
        x = mc[q].to_numpy()
        sd, fo = np.std(x, ddof=1), math.sqrt(var[v])
        d = x - x.mean()
        se = sd * math.sqrt((np.mean(d**4) / np.mean(d**2) ** 2 - 1) / (4 * x.size))
        assert abs(sd - fo) <= 3 * se + 0.02 * fo, (q, sd, fo, se)


def test_stacked_metrics_gradients_and_monte_carlo_have_the_bits_of_one_chain_at_a_time(quadratic):
    # chain_metrics_stack / pair_gradients_stack / monte_carlo (stacked) against chain_metrics,
    # pair_gradients and the per-chain loop the study ran before: identical bits, on mis-set
    # chains of both resolutions whose pair sometimes changes
    _, setup, ch = quadratic
    err = _setting_errors(ch.angles_deg.size, 2.5, 40, 21)
    ang = np.vstack([ch.angles_deg[None, :], fold_angle(ch.angles_deg[None, :] + err),
                     round_angles(ch.angles_deg, 0.3)[None, :]])
    got = chain_metrics_stack(ang, setup)
    grads = pair_gradients_stack(got, ang, setup)
    for i, a in enumerate(ang):
        c = setup.chain(a)
        modes = eigenmodes(c)
        ref = chain_metrics(c, setup, modes)
        assert got.row(i) == ref
        assert np.array_equal(grads[i], pair_gradients(c, setup, int(ref["mode_low"]), int(ref["mode_high"]), modes))
    mc = monte_carlo(ch.angles_deg, err, setup)
    pair0 = (got.mode_low[0], got.mode_high[0])
    loop = pd.DataFrame([{"sample": s, **got.row(s + 1), "bo_pair_changed": float((got.mode_low[s + 1], got.mode_high[s + 1])
                                                                                     != pair0)} for s in range(err.shape[0])])
    pd.testing.assert_frame_equal(mc, loop, check_exact=True)
    assert 0 < mc["bo_pair_changed"].sum() < len(mc)


def test_objective_table_evaluates_each_rounded_chain_once_as_alone(config, material, small_search, claims):
    # rows that round to the same angles share one evaluation: every row equals its own chain's
    # chain_metrics and setting_variance, as objective_table computed them row by row
    lin_base, lin_setup = _family(config, material, "linear")
    obj = objective_table(small_search, lin_base, lin_setup, Claim.from_row(claims.loc["linear"]), [2.5])
    assert len(obj) == len(small_search)
    for _, r in obj.iterrows():
        spec = replace(lin_base, graded_contacts=r["graded_contacts"], soft_angle_deg=float(r["soft_angle_deg"]),
                       f_b_start_hz=float(r["f_b_start_hz"]), f_b_end_hz=float(r["f_b_end_hz"]), angle_resolution_deg=None)
        c = lin_setup.chain(round_angles(design_angles(spec, lin_setup.material, lin_setup.precompression_N), 2.5))
        met = chain_metrics(c, lin_setup)
        var = setting_variance(c, lin_setup, 2.5, met)
        assert all(r[k] == v for k, v in {**met, **var}.items())


def test_common_random_numbers():
    a, b = _setting_errors(20, 0.3, 50, 15), _setting_errors(20, 2.5, 50, 15)
    np.testing.assert_allclose(a / 0.3, b / 2.5, rtol=1e-12)
    assert np.abs(a).max() <= 0.15 and np.abs(a).max() > 0.14


def test_paired_gain_by_hand():
    claim = Claim(10, 21, 2.0e-3)
    ref = pd.DataFrame({"bo_period_s": [1.8e-3, 2.2e-3, 2.0e-3, 2.06e-3], "loc_first_particle": [10, 10, 9, 10],
                        "loc_last_particle": [21, 21, 21, 21]})
    new = ref.assign(bo_period_s=[1.9e-3, 2.1e-3, 2.0e-3, 2.03e-3])
    g = paired_gain(ref, new, claim, 50, 0)
    assert g["gain_std_ratio"] == pytest.approx(np.std(ref.bo_period_s) / np.std(new.bo_period_s))
    assert g["gain_period_fraction"] == pytest.approx(0.5 - 0.25)  # within +-5 %: 2 of 4 vs 1 of 4
    assert g["gain_claim_fraction"] == pytest.approx(0.25 - 0.0)  # 2.03 ms at 10-21 only in new
    jr = np.array([4.0, 4.0, 1.0, 0.36])  # ((T - T*)/(0.05 T*))^2 + range terms
    jn = np.array([1.0, 1.0, 1.0, 0.09])
    np.testing.assert_allclose(sample_mismatch(ref, claim), jr)
    assert g["gain_objective_ratio"] == pytest.approx(jr.mean() / jn.mean())
    assert paired_gain(ref, ref, claim, 20, 0)["gain_std_ratio_se"] == 0.0


@pytest.fixture(scope="module")
def small_search(config, material, claims):
    # a 3 x 3 linear search around the configured fit, the design_search table's columns
    from granular_wsl.studies.design import design_search_table

    d = resolve_design(config["designs"], "linear")
    s = dict(d["search"], graded_contacts=["odd"], soft_angle_deg=[90.0], f_b_start_hz=[19750.0, 20250.0, 250.0],
             f_b_end_hz=[18750.0, 19250.0, 250.0], fwhm_s=8.2e-4, duration_s=0.03, dt_s=1e-5, fraction=0.9)
    return design_search_table("linear", {**d, "search": s}, material, config["precompression_N"],
                               Boundary.from_config(config["boundary"]), config["damping_tau_s"],
                               config["contact_law"]["eccentricity"], claims.loc["linear"])


def test_fit_is_the_least_mismatch_row_and_refine_is_centred_on_it(small_search):
    fit = fit_row(small_search)
    assert (fit.f_b_start_hz, fit.f_b_end_hz) == (20000.0, 19000.0)
    ref = refine_rows(small_search, 200.0, 5)
    extra = ref[ref.source == "refine"]
    assert len(extra) == 25 and extra.index.min() > small_search.index.max()
    assert sorted(set(extra.f_b_end_hz)) == pytest.approx([18800.0, 18900.0, 19000.0, 19100.0, 19200.0])
    with pytest.raises(ValueError, match="mismatch"):
        fit_row(small_search.drop(columns="mismatch"))


def test_selection_is_the_brute_force_monte_carlo_optimum(config, material, small_search, claims):
    # every candidate (the 9 grid rows and a 5 x 5 refinement) evaluated by a Monte Carlo of 120
    # chains on draws independent of the screen's: the chosen design's J lies within 2 standard
    # errors of the least J among the candidates that meet the claim at r = 0.3 deg
    base, setup = _family(config, material, "linear")
    claim = Claim.from_row(claims.loc["linear"])
    search = refine_rows(small_search, 200.0, 5)
    obj = objective_table(search, base, setup, claim, [0.3])
    best, screen = select_robust(obj, search, base, setup, claim, 0.3, RobustScreen(top_k=4, samples=60, seed=16))
    assert best.meets_claim_nominal == 1 and len(screen) <= 4
    cand = obj[obj.meets_claim_nominal == 1]
    assert len(cand) >= 3  # a choice to make
    err = _setting_errors(base.n_contacts, 0.3, 120, 99)
    J = {}
    for _, r in cand.iterrows():
        row = search.loc[int(r.search_row)]
        spec = replace(base, f_b_start_hz=float(row.f_b_start_hz), f_b_end_hz=float(row.f_b_end_hz),
                       angle_resolution_deg=0.3)
        ang = design_angles(spec, setup.material, setup.precompression_N, setup.model)  # rounded by the spec
        mc = monte_carlo(ang, err, setup)
        j = sample_mismatch(mc, claim)
        J[int(r.search_row)] = (j.mean(), j.std(ddof=1) / math.sqrt(j.size))
        # the first-order period part of J against the sampled mean of ((T - T*)/(w T*))^2: within
        # 3 standard errors of that mean plus 10 % (first order at +-0.15 deg on 4 deg contacts
        # leaves ~6 % in the std, 12 % in the variance; the rounding part is exact in both)
        jt = ((mc.bo_period_s - claim.bo_period_s) / (claim.period_weight * claim.bo_period_s)) ** 2
        se_t = jt.std(ddof=1) / math.sqrt(jt.size)
        assert abs(r.objective_period - jt.mean()) <= 3 * se_t + 0.1 * jt.mean(), (int(r.search_row), se_t)
    jmin = min(m for m, _ in J.values())
    jb, se = J[int(best.search_row)]
    assert jb <= jmin + 2 * se, (jb, jmin, se)


def test_study_rows_and_seed_guard(config, material, small_search, claims):
    base, setup = _family(config, material, "linear")
    claim = Claim.from_row(claims.loc["linear"])
    with pytest.raises(ValueError, match="screening seed"):
        robust_design_study("linear", small_search, base, setup, claim,
                            RobustDesignSettings((0.3,), 20, 5, screen=RobustScreen(seed=5)))
    st = robust_design_study("linear", small_search, base, setup, claim,
                             RobustDesignSettings((0.3,), 40, 15, screen=RobustScreen(top_k=2, samples=20), bootstrap=20))
    s = st.summary.set_index("role")
    assert list(s.index) == ["fit_exact", "fit_rounded", "robust"]
    # the fit at exact angles is the search's choice, the rounded one its 0.3 deg rounding
    exact = np.array(s.loc["fit_exact", "angles_deg"].split(), float)
    rounded = np.array(s.loc["fit_rounded", "angles_deg"].split(), float)
    np.testing.assert_allclose(rounded, round_angles(exact, 0.3), atol=5e-5)
    assert s.loc["fit_exact", "meets_claim_nominal"] == 1
    assert np.isfinite(s.loc["robust", ["gain_std_ratio", "gain_objective_ratio", "gain_claim_fraction"]]).all()
    assert len(st.samples) == 3 * 40


def test_rounded_angles_of_many_designs_equal_rounding_design_angles() -> None:
    """rounded_design_angles (fast roots, design_angles' own root near a rounding boundary) gives
    the angles of round_angles(design_angles(...)) bit for bit, at both resolutions; a design the
    contact law cannot realise gets design_angles' error. Designs of another material and F0, and
    one whose graded angle sits on a boundary of the 0.3 deg grid (12.15 deg, inside the margin)."""
    from granular_wsl.physics.params import Material
    from granular_wsl.studies.design import angle_for_stiffness, stiffness_of_angle
    from granular_wsl.studies.robust_chain import _roots_of_beta, rounded_design_angles

    mat = Material(density=2500.0, youngs_modulus=6.3e10, poisson_ratio=0.22, radius=8e-3, height=15e-3)
    f0 = 60.0
    on_boundary = float(np.sqrt(2 * stiffness_of_angle(12.15, mat, f0) / mat.mass) / (2 * np.pi))
    rng = np.random.default_rng(2)
    specs = [DesignSpec("r", "linear", float(a), float(b), graded_contacts=g, soft_angle_deg=s)
             for a, b, g, s in zip(rng.uniform(17e3, 26e3, 30), rng.uniform(17e3, 26e3, 30), ["even", "odd"] * 15,
                                   [90.0, 60.0, 40.0] * 10)]
    specs += [DesignSpec("edge", "linear", on_boundary, on_boundary, graded_contacts="odd"),
              DesignSpec("too_stiff", "linear", 21e3, 2e6), DesignSpec("too_soft", "linear", 5e3, 5e3)]
    got = rounded_design_angles(specs, mat, f0, "approx", [0.3, 2.5])
    for spec, g in zip(specs, got):
        try:
            exact = design_angles(spec, mat, f0, rounded=False)
        except ValueError as err:
            assert isinstance(g, ValueError) and str(g) == str(err)
            continue
        for r in (0.3, 2.5):
            assert np.array_equal(g[r], round_angles(exact, r)), (spec, r)
    assert np.allclose(design_angles(specs[-3], mat, f0, rounded=False)[0::2], 12.15, atol=1e-11)  # on the boundary
    # the fast roots themselves: within 1e-12 deg of brentq's (whose own tolerance is 1e-13 + 1e-14 |alpha|)
    k = stiffness_of_angle(90.0, mat, f0) * rng.uniform(1.001, 8.0, 400)
    ref = np.array([angle_for_stiffness(x, mat, f0) for x in k])
    fast = _roots_of_beta(np.log((k / (1.5 * f0 ** (1 / 3))) ** 1.5), mat, "approx")
    assert np.max(np.abs(fast - ref)) < 2e-12
