"""Every uncertainty and coverage the studies report, against a case with a known answer.

* The tolerance budget (``tolerance.tolerance_budget``, ``budget_check``, ``_misses``): its
  promise is that a target half-width T met with coverage factor k holds ~erf(k / sqrt 2) of
  the chains (95.4 % for k = 2) when the quantity is a near-Gaussian sum of the contacts'
  uniform errors. Checked on a linear quantity of 20 equal contributions (a sum of 20
  uniforms: within 0.1 % of Gaussian), and on the Monte Carlo of real chains (the Fig. 5
  linear design's T_B, first order holding at the budget's 0.03 deg) against the first-order
  prediction; coverage 1 against 2 halves the tolerances.
* The calibration's parameter errors (``calibration.fit``): the standard error is the
  Jacobian's, (J^T C^-1 J)^-1 inflated by max(1, chi^2/dof), recomputed here by central
  differences; its coverage by simulation of seeded synthetic measurements.
* The robust design's standard errors (``robust_design.summarise``, ``paired_gain``): binomial,
  kurtosis and paired-bootstrap errors against their spread over replicated samples.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import scipy
from helpers.fig5_fits import fitted_spec

from granular_wsl.analysis.sensitivity import angle_gradients, sensitivity_table
from granular_wsl.physics.chain import ChainFactory
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.params import Boundary
from granular_wsl.studies import calibration as cal
from granular_wsl.studies import robust_design as rd
from granular_wsl.studies.angle_errors import uniform_errors
from granular_wsl.studies.design import design_chain
from granular_wsl.studies.tolerance import (
    Target,
    _misses,
    budget_check,
    first_order_sigma,
    tolerance_budget,
)

GAUSS_2 = math.erf(2 / math.sqrt(2))  # 0.9545
GAUSS_1 = math.erf(1 / math.sqrt(2))  # 0.6827


# ------------------------------------------------------------------ tolerance budget
def _linear_table(n_contacts: int = 20, g: float = 120.0, nominal: float = 2.0e4) -> pd.DataFrame:
    """A sensitivity table of one quantity with the same angle gradient g (Hz/deg) on every
    contact (as ``analysis.sensitivity.sensitivity_table`` writes it)."""
    return pd.DataFrame({"quantity": "WSL1_freq_hz", "parameter": "angle_deg", "contact": np.arange(1, n_contacts + 1),
                         "value": nominal, "derivative": g})


@pytest.mark.parametrize("allocation", ["equal", "sensitivity_weighted"])
def test_a_budget_of_equal_contributions_covers_what_its_coverage_factor_promises(allocation):
    # Q = Q0 + sum_j g e_j with e_j uniform in +-t_j: the sum of 20 equal uniforms has excess
    # kurtosis -1.2/20 = -0.06, so P(|Q - Q0| <= 2 sigma) = 95.45 % + 0.05 % (Edgeworth) and
    # P(<= 1 sigma) = 68.3 % - 0.1 %; 100,000 draws know a fraction to 0.15 % (1 sd). So
    # 95.4 +- 1 % and 68.3 +- 1 %, as the budget promises, with room only for the method
    table, angles = _linear_table(), np.full(20, 40.0)
    for k, promised in ((2.0, GAUSS_2), (1.0, GAUSS_1)):
        target = Target("WSL1_freq_hz", 0.01, True, k)
        b = tolerance_budget(table, angles, [target], max_tolerance_deg=5.0, allocation=allocation)
        tol = b[b.quantity == "all"].sort_values("contact").tolerance_deg.to_numpy()
        assert np.all(tol < 5.0)  # no cap binds: the allocation alone sets the tolerances
        err = uniform_errors(tol, tol.size, np.random.SeedSequence(5), 100_000)
        inside = np.abs(err @ np.full(20, 120.0)) <= 0.01 * 2.0e4
        assert np.mean(inside) == pytest.approx(promised, abs=0.01), (k, allocation)


@pytest.mark.parametrize("allocation", ["equal", "sensitivity_weighted"])
def test_coverage_one_against_two_halves_the_tolerances(allocation):
    # sigma_Q is linear in the tolerances (sum g_j^2 t_j^2 / 3 = (T / k)^2): k = 1 asks for
    # twice the sigma of k = 2, so every uncapped tolerance doubles, on an unequal gradient too
    g = np.array([-911.3, 0.0, -41.9, 3.0, 55.0])  # weighted: the 0 contact sits at its cap in both
    table = _linear_table(5).assign(derivative=g)
    angles = np.full(5, 40.0)
    one, two = (tolerance_budget(table, angles, [Target("WSL1_freq_hz", 0.002, True, k)], 20.0, allocation)
                for k in (1.0, 2.0))
    t1, t2 = (b[b.quantity == "all"].sort_values("contact") for b in (one, two))
    free = (t1.tolerance_deg < t1.cap_deg).to_numpy()
    assert free.sum() >= 4 and np.all(t2.tolerance_deg[free] < t2.cap_deg[free])
    np.testing.assert_allclose(t1.tolerance_deg[free], 2 * t2.tolerance_deg[free], rtol=1e-9)
    row1, row2 = (b[b.quantity == "WSL1_freq_hz"].iloc[0] for b in (one, two))
    assert row1.target_sigma == pytest.approx(2 * row2.target_sigma, rel=1e-12)
    assert row2.target_sigma == pytest.approx(row2.target_half_width / 2.0, rel=1e-12)


@pytest.mark.parametrize("k", [1.0, 2.0, 3.0])
def test_a_budget_misses_when_its_check_falls_two_standard_errors_short(k):
    # _misses: a budget whose Monte Carlo holds fewer chains than erf(k / sqrt 2) by more than
    # two binomial standard errors is re-allocated; 1.9 se short is sampling noise, 2.1 se not
    n = 2000
    p = math.erf(k / math.sqrt(2))
    se = math.sqrt(p * (1 - p) / n)

    def check(frac: float) -> pd.DataFrame:
        return pd.DataFrame({"tolerances": ["allocated", "equal"], "coverage": [k, k],
                             "mc_fraction_within_target": [frac, 0.0]})  # the equal row is not judged

    assert not _misses(check(p - 1.9 * se), n)
    assert _misses(check(p - 2.1 * se), n)


@pytest.fixture(scope="module")
def linear_design(config, material):
    bnd = Boundary.from_config(config["boundary"])
    chain = design_chain(fitted_spec(config, "linear"), material, config["precompression_N"], bnd)
    exc = GaussianPulse(3.8e-9, 18000.0, 8.2e-4)  # the bo_linear scene's pulse
    return chain, bnd, exc, sensitivity_table(chain, material, bo_excitation=exc)


def test_the_budget_check_of_real_chains_meets_the_first_order_coverage(linear_design, material, config):
    # T_B of the Fig. 5 linear design within +-5 % at k = 2, one tolerance for every contact
    # (0.030 deg): the 10 graded contacts contribute unequally (effective number 4.8, excess
    # kurtosis -0.25), so the first-order prediction of the coverage is 95.7 % (10^6 draws of
    # the linear model), within 1 % of the promised 95.4 %. The rebuilt chains (Eq. 2, Eq. 5,
    # the dominant pair re-picked) must agree with it to 3 binomial sd of 300 chains (1.2 %)
    chain, bnd, exc, table = linear_design
    targets = [Target("bo_period_s", 0.05, True, 2.0)]
    b = tolerance_budget(table, chain.angles_deg, targets, 5.0, "equal")
    _, nominal, g = angle_gradients(table, ["bo_period_s"])
    tol = b[b.quantity == "all"].sort_values("contact").tolerance_deg.to_numpy()
    lin = uniform_errors(tol, tol.size, np.random.SeedSequence(1), 1_000_000) @ g[0]
    predicted = float(np.mean(np.abs(lin) <= 0.05 * nominal[0]))
    assert predicted == pytest.approx(GAUSS_2, abs=0.01)
    n = 300
    chk = budget_check(b, targets, chain.angles_deg, ChainFactory(material, config["precompression_N"], bnd), n, 3,
                       bo_excitation=exc).set_index("tolerances")
    got = chk.mc_fraction_within_target["equal"]
    assert got == pytest.approx(predicted, abs=3 * math.sqrt(predicted * (1 - predicted) / n))
    assert chk.coverage["equal"] == 2.0 and not _misses(chk.reset_index(), n)
    # and the Monte Carlo sigma is the first-order one within its standard error (x3) and 2 %
    # of second-order terms (the 90 deg contacts enter only at second order, at 0.03 deg: 1e-4)
    assert abs(chk.mc_sigma["equal"] - chk.first_order_sigma["equal"]) < 3 * chk.mc_sigma_se["equal"] + \
        0.02 * chk.first_order_sigma["equal"]


def test_budget_columns_state_their_first_order_sigma_exactly(linear_design):
    chain, _, _, table = linear_design
    targets = [Target("bo_period_s", 0.05, True, 2.0), Target("bo_low_centre_particle", 1.0, False, 2.0)]
    b = tolerance_budget(table, chain.angles_deg, targets, 5.0)
    comb = b[b.quantity == "all"].sort_values("contact").tolerance_deg.to_numpy()
    for t in targets:
        rows = b[b.quantity == t.quantity].sort_values("contact")
        g, tol = rows.derivative.to_numpy(), rows.tolerance_deg.to_numpy()
        r0 = rows.iloc[0]
        half = t.half_width * abs(r0.nominal) if t.relative else t.half_width
        assert (r0.target_half_width, r0.target_sigma) == pytest.approx((half, half / t.coverage), rel=1e-12)
        # a uniform error in +-t has sigma t / sqrt 3: the target's own tolerances meet its
        # sigma exactly, unless every contact sits at its cap (then they beat it)
        own = float(first_order_sigma(g, tol / math.sqrt(3.0))[0])
        at_caps = np.allclose(tol, rows.cap_deg)
        assert own <= r0.target_sigma * (1 + 1e-9) and (at_caps or own == pytest.approx(r0.target_sigma, rel=1e-9))
        assert r0.sigma_at_tolerance == pytest.approx(float(first_order_sigma(g, comb / math.sqrt(3.0))[0]), rel=1e-12)


# ------------------------------------------------------------------------ calibration
@pytest.fixture(scope="module")
def model(config, material):
    return cal.ChainModel(tuple(config["chains"]["paper"]["angles_deg"]), material,
                          config["precompression_N"], Boundary.from_config(config["boundary"]))


@pytest.fixture(scope="module")
def ref(model):
    return cal.reference_for(model)


def _jacobian_std(model, ref, name: str, value: float, sigma, chi2: float, dof: int) -> float:
    """The fit's standard error recomputed by central differences: (J^T C^-1 J)^-1 of the
    internal parameter (log p for a positive one), times max(1, chi2 / dof), back to p."""
    log = name in cal.LOG_PARAMETERS
    h = 1e-5

    def f(x):
        return cal.wsl_frequencies(model, {name: value * math.exp(x) if log else value + x}, ref)

    J = (f(h) - f(-h)) / (2 * h)
    C = np.diag(np.asarray(sigma, float) ** 2) if np.ndim(sigma) == 1 else np.asarray(sigma, float)
    var = 1.0 / float(J @ np.linalg.solve(C, J)) * max(1.0, chi2 / dof)
    return math.sqrt(var) * (value if log else 1.0)


@pytest.mark.parametrize("name,truth,sigma", [
    ("stiffening", 1.2, np.full(3, 20.0)),                 # chi2/dof < 1 for this draw: no inflation
    ("stiffening", 1.2, np.full(3, 2.0)),                  # sigma 10x too small: chi2/dof ~ 100, inflated
    ("youngs_modulus", 8.6e10, np.array([40.0, 30.0, 20.0])),
    ("exponent", 1.6, np.array([[900.0, 300.0, 0.0], [300.0, 400.0, 50.0], [0.0, 50.0, 400.0]])),  # GLS
])
def test_calibration_standard_error_is_the_inflated_jacobian_one(model, ref, name, truth, sigma):
    y = cal.synthetic_measurement(model, {name: truth}, ref, 20.0, seed=2)
    r = cal.fit(model, y, sigma, [name], ref, starts=[{}])
    assert r.inflation == pytest.approx(max(1.0, r.chi2 / r.dof), rel=1e-12)
    # central differences with h = 1e-5 in the internal parameter: truncation ~h^2 = 1e-10; the
    # fit's own Jacobian (diff_step 1e-7) and the minimum found (xtol 1e-12) agree to ~1e-6
    want = _jacobian_std(model, ref, name, float(r.values[0]), sigma, r.chi2, r.dof)
    assert r.std[0] == pytest.approx(want, rel=1e-4)


def test_calibration_errors_cover_the_truth_as_stated(model, ref):
    # 100 seeded measurements of the WSLs of a chain stiffened by s = 1.2, 20 Hz noise, fitted
    # with the true sigma: the raw z = (s_fit - s) / std_raw is N(0, 1) (the model is linear in
    # log s to ~1e-4 over +-3 std) and chi^2 ~ chi^2_2; the quoted std (inflated by
    # max(1, chi^2/2)) then covers s in P = E[P(|Z| <= sqrt(max(1, X/2)))] = 73.1 % of fits.
    # Binomial sd at 100 fits: 4.4 %; sd of the sd of z: 7.1 %; sd of mean chi^2: 0.2 (x3 each)
    n, truth, noise = 100, 1.2, 20.0
    f0 = cal.wsl_frequencies(model, {"stiffening": truth}, ref)
    rng = np.random.default_rng(21)
    z_raw, z, chi2 = [], [], []
    for _ in range(n):
        r = cal.fit(model, f0 + rng.normal(0.0, noise, f0.size), np.full(3, noise), ["stiffening"], ref, starts=[{}])
        z.append((r.values[0] - truth) / r.std[0])
        z_raw.append(z[-1] * math.sqrt(r.inflation))
        chi2.append(r.chi2)
    z_raw, z = np.array(z_raw), np.array(z)
    assert abs(z_raw.mean()) < 3 / math.sqrt(n) and z_raw.std(ddof=1) == pytest.approx(1.0, abs=3 / math.sqrt(2 * n))
    assert np.mean(chi2) == pytest.approx(2.0, abs=3 * 2.0 / math.sqrt(n))
    stated = scipy.integrate.quad(lambda x: scipy.stats.chi2.pdf(x, 2) * math.erf(math.sqrt(max(1.0, x / 2)) / math.sqrt(2)),
                                  0, np.inf)[0]
    assert stated == pytest.approx(0.731, abs=1e-3)
    assert np.mean(np.abs(z) <= 1) == pytest.approx(stated, abs=3 * math.sqrt(stated * (1 - stated) / n))


def test_calibration_inflation_restores_coverage_when_sigmas_are_understated(model, ref):
    # noise 20 Hz, stated 5 Hz: chi^2/dof ~ 16 > 1 in nearly every fit, and the inflated
    # std is the raw one times sqrt(chi^2 / 2), so z follows Student's t with 2 dof:
    # P(|t_2| <= 1) = 1/sqrt(3) = 57.7 % (binomial sd at 60 fits: 6.4 %, x3); uninflated, the
    # interval would be 4x too narrow (coverage ~20 %)
    n, truth = 60, 1.2
    f0 = cal.wsl_frequencies(model, {"stiffening": truth}, ref)
    rng = np.random.default_rng(22)
    z = [(r.values[0] - truth) / r.std[0]
         for r in (cal.fit(model, f0 + rng.normal(0.0, 20.0, 3), np.full(3, 5.0), ["stiffening"], ref, starts=[{}])
                   for _ in range(n))]
    p = 1 / math.sqrt(3)
    assert np.mean(np.abs(z) <= 1) == pytest.approx(p, abs=3 * math.sqrt(p * (1 - p) / n))


# ---------------------------------------------------------------------- robust design
CLAIM = rd.Claim(10, 21, 2.43e-3)


def _samples(rng, n: int, shift: float = 0.0) -> pd.DataFrame:
    """n sampled chains: T_B uniform around the claim, ranges hitting it with known odds."""
    T = CLAIM.bo_period_s * (1 + shift + rng.uniform(-0.08, 0.08, n))
    first = np.where(rng.random(n) < 0.7, 10, 9)
    return pd.DataFrame({"bo_period_s": T, "loc_first_particle": first, "loc_last_particle": np.full(n, 21)})


def test_robust_design_standard_errors_match_their_spread():
    # 300 replicated Monte Carlos of 300 chains: the mean stated standard error of each fraction
    # (binomial) and of the T_B std (kurtosis formula) equals the spread of the estimate over
    # the replicates to the precision of an sd from 300 values, sqrt(1 / 600) = 4.1 % (x3)
    rng = np.random.default_rng(31)
    rows = [rd.summarise(_samples(rng, 300), CLAIM) for _ in range(300)]
    df = pd.DataFrame(rows)
    for key in ("frac_period_within_5pct", "frac_loc_first_claim", "frac_all_claim", "bo_period_std_s"):
        se = "bo_period_std_se_s" if key == "bo_period_std_s" else key + "_se"
        assert df[se].mean() == pytest.approx(df[key].std(ddof=1), rel=0.125), key


def test_paired_bootstrap_errors_match_the_spread_of_the_paired_gains():
    # the same draws for both designs (a new design shifted by 1 %, 20 % tighter, with an
    # error of its own): the
    # paired-bootstrap se of each gain against its spread over 100 replicates (sd known to
    # sqrt(1/200) = 7 %; a 30-resample bootstrap se to 13 % each, averaged over 100: 1.3 %)
    rng = np.random.default_rng(32)
    gains = []
    for k in range(100):
        u = rng.uniform(-0.08, 0.08, 300)
        first = np.where(rng.random(300) < 0.7, 10, 9)
        ref = pd.DataFrame({"bo_period_s": CLAIM.bo_period_s * (1 + u), "loc_first_particle": first,
                            "loc_last_particle": 21})
        new = ref.assign(bo_period_s=CLAIM.bo_period_s * (1.01 + 0.8 * u + rng.uniform(-0.03, 0.03, 300)))
        gains.append(rd.paired_gain(ref, new, CLAIM, 30, seed=k))
    g = pd.DataFrame(gains)
    for name in ("gain_std_ratio", "gain_period_fraction", "gain_claim_fraction"):
        assert g[name + "_se"].mean() == pytest.approx(g[name].std(ddof=1), rel=0.2), name


def test_robust_design_fractions_carry_their_binomial_error():
    # 7 of 20 chains keep T_B within 5 %, 14 have the claimed first particle, 5 of those both:
    # p and sqrt(p (1 - p) / n) by hand
    T = np.full(20, CLAIM.bo_period_s * 1.2)
    T[:7] = CLAIM.bo_period_s * 1.01
    first = np.full(20, 9)
    first[2:16] = 10
    s = rd.summarise(pd.DataFrame({"bo_period_s": T, "loc_first_particle": first, "loc_last_particle": 21}), CLAIM)
    for key, k in (("frac_period_within_5pct", 7), ("frac_loc_first_claim", 14), ("frac_all_claim", 5)):
        p = k / 20
        assert (s[key], s[key + "_se"]) == pytest.approx((p, math.sqrt(p * (1 - p) / 20)), rel=1e-12), key


def test_paired_bootstrap_error_of_a_fraction_gain_is_the_paired_differences_error():
    # for a difference of paired indicators d_i the bootstrap se tends to sd(d) / sqrt(n); with
    # 300 resamples the bootstrap se is itself known to sqrt(1 / 600) = 4 % (x3)
    rng = np.random.default_rng(33)
    u = rng.uniform(-0.08, 0.08, 2000)
    first = np.where(rng.random(2000) < 0.7, 10, 9)
    ref = pd.DataFrame({"bo_period_s": CLAIM.bo_period_s * (1 + u), "loc_first_particle": first, "loc_last_particle": 21})
    new = ref.assign(bo_period_s=CLAIM.bo_period_s * (1.01 + 0.8 * u + rng.uniform(-0.03, 0.03, 2000)))
    g = rd.paired_gain(ref, new, CLAIM, 300, seed=1)
    hit = lambda df: (np.abs(df.bo_period_s / CLAIM.bo_period_s - 1) <= 0.05) & (df.loc_first_particle == 10)  # noqa: E731
    d = hit(new).astype(float) - hit(ref).astype(float)
    assert g["gain_claim_fraction"] == pytest.approx(d.mean(), abs=1e-12)
    assert g["gain_claim_fraction_se"] == pytest.approx(d.std(ddof=0) / math.sqrt(d.size), rel=0.12)
