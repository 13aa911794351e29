"""Intervals of a Monte Carlo sample's mean and standard deviation (analysis.mc_stats), against
scipy and by their coverage in simulated samples of known sigma."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from granular_wsl.analysis import mc_stats


def _coverage(ci, draw, sigma, trials=2000, seed=0):
    rng = np.random.default_rng(seed)
    hit = 0
    for _ in range(trials):
        lo, hi = ci(draw(rng))
        hit += lo <= sigma <= hi
    return hit / trials


def test_excess_kurtosis_equals_scipy_unbiased_g2():
    x = np.random.default_rng(1).exponential(size=300)
    assert mc_stats.excess_kurtosis(x) == pytest.approx(stats.kurtosis(x, fisher=True, bias=False), rel=1e-12)


def test_mean_ci_equals_scipy_t_interval():
    x = np.random.default_rng(2).normal(3.0, 2.0, size=50)
    want = stats.t.interval(0.95, x.size - 1, loc=x.mean(), scale=stats.sem(x))
    np.testing.assert_allclose(mc_stats.mean_ci(x), want, rtol=1e-12)


def test_chi2_interval_inverts_the_chi2_quantiles():
    # independent route: sigma_lo is the sigma at which (n-1) s^2 / sigma^2 is chi2's 97.5 % point
    x = np.random.default_rng(3).normal(size=12)
    lo, hi = mc_stats.std_ci_chi2(x)
    q = (x.size - 1) * x.var(ddof=1)
    assert stats.chi2.cdf(q / lo**2, x.size - 1) == pytest.approx(0.975, abs=1e-10)
    assert stats.chi2.cdf(q / hi**2, x.size - 1) == pytest.approx(0.025, abs=1e-10)


def test_kurtosis_interval_tends_to_the_chi2_one_for_normal_samples():
    x = np.random.default_rng(4).normal(size=20_000)
    # both have relative half-width 1.96/sqrt(2n) = 0.98 %; they differ by the kurtosis estimate's
    # noise (sd of G2 ~ sqrt(24/n) = 0.035, moving the width by ~0.9 %) and by O(1/n) terms
    np.testing.assert_allclose(mc_stats.std_ci_kurtosis(x), mc_stats.std_ci_chi2(x), rtol=5e-4)


# coverage of 2000 trials: binomial sd sqrt(0.95 * 0.05 / 2000) = 0.005
@pytest.mark.parametrize("n", [10, 100])
def test_chi2_interval_covers_95_percent_of_normal_samples(n):
    cov = _coverage(mc_stats.std_ci_chi2, lambda r: r.normal(0.0, 2.0, n), 2.0)
    assert cov == pytest.approx(0.95, abs=0.015)


def test_uniform_errors_need_the_kurtosis_correction():
    """Uniform samples (excess kurtosis -1.2, the angle-error model): chi-square over-covers,
    the kurtosis-corrected interval holds 95 %."""
    n, sigma = 400, 1.0 / math.sqrt(3.0)
    draw = lambda r: r.uniform(-1.0, 1.0, n)  # noqa: E731
    assert _coverage(mc_stats.std_ci_chi2, draw, sigma) > 0.985
    assert _coverage(mc_stats.std_ci_kurtosis, draw, sigma) == pytest.approx(0.95, abs=0.015)


def test_heavy_tails_break_the_chi2_interval_not_the_corrected_one():
    n, sigma = 400, math.sqrt(2.0)  # Laplace(scale 1): excess kurtosis 3
    draw = lambda r: r.laplace(0.0, 1.0, n)  # noqa: E731
    assert _coverage(mc_stats.std_ci_chi2, draw, sigma) < 0.85
    # the asymptotic interval converges slowly for heavy tails: a little under 95 % at n = 400
    assert 0.91 < _coverage(mc_stats.std_ci_kurtosis, draw, sigma) < 0.97


def test_n_for_std_precision_reaches_the_target_half_width():
    z = stats.norm.ppf(0.975)
    assert mc_stats.n_for_std_precision(0.0) == math.ceil(z**2 * 2 / 4e-4) == 19208
    n = mc_stats.n_for_std_precision(-1.2)
    assert n == 7683
    x = np.random.default_rng(5).uniform(-1.0, 1.0, n)
    lo, hi = mc_stats.std_ci_kurtosis(x)
    # half-width on the log scale 1 % by construction; the kurtosis estimate's noise at n = 7683
    # (sd ~0.01 on -1.2) moves it by < 1 %
    assert (hi - lo) / (2 * x.std(ddof=1)) == pytest.approx(0.01, rel=0.02)


@pytest.mark.parametrize("bad", [[1.0], [1.0, math.nan, 2.0, 3.0], [[1.0, 2.0], [3.0, 4.0]]])
def test_bad_samples_are_refused(bad):
    with pytest.raises(ValueError, match="finite values"):
        mc_stats.std_ci_kurtosis(bad)


def test_bad_level_is_refused():
    with pytest.raises(ValueError, match="confidence level"):
        mc_stats.mean_ci([1.0, 2.0], level=95)
