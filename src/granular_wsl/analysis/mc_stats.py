"""Confidence intervals of a Monte Carlo sample's mean and standard deviation.

Mean: Student t, mean +- t_{n-1, 1-a/2} s / sqrt(n).

Standard deviation, two intervals:

* normal theory (chi-square): (n-1) s^2 / sigma^2 ~ chi2_{n-1} for normal samples, so
  sigma in [s sqrt((n-1)/chi2_{1-a/2}), s sqrt((n-1)/chi2_{a/2})]. Exact for normal data,
  too wide for light tails (a uniform error model: excess kurtosis -1.2) and too narrow for
  heavy ones.
* kurtosis-corrected (asymptotic, any distribution with a finite fourth moment):
  Var(s^2) = sigma^4 (2/(n-1) + g2/n) with g2 the excess kurtosis, so by the delta method
  Var(ln s) = (2/(n-1) + g2/n) / 4 and sigma in s exp(+-z sqrt(Var(ln s))), with the sample
  excess kurtosis (``excess_kurtosis``, the unbiased G2 of scipy.stats.kurtosis(bias=False))
  in place of g2. This is the interval the angle-tolerance tables quote as ``freq_std_ci_*``.

Sample size for a target: the kurtosis-corrected interval has relative half-width
z sqrt((2 + g2) / (4 n)) on the log scale for large n, so a relative half-width eps needs
n = z^2 (2 + g2) / (4 eps^2): 19,208 samples for +-1 % at 95 % on normal data, 7,683 on
uniform data (g2 = -1.2).
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import scipy

__all__ = ["excess_kurtosis", "mean_ci", "std_ci_chi2", "std_ci_kurtosis", "n_for_std_precision"]


def _sample(x: Sequence[float], n_min: int, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim != 1 or a.size < n_min or not np.all(np.isfinite(a)):
        raise ValueError(f"{what} needs >= {n_min} finite values in a 1-D sample, got shape {a.shape}")
    return a


def _check_level(level: float) -> None:
    if not 0.0 < level < 1.0:
        raise ValueError(f"confidence level must lie in (0, 1), got {level!r}")


def excess_kurtosis(x: Sequence[float]) -> float:
    """Unbiased sample excess kurtosis G2 (0 for normal data, -1.2 for uniform); needs n >= 4."""
    a = _sample(x, 4, "excess_kurtosis")
    n = a.size
    d = a - a.mean()
    m2, m4 = np.mean(d**2), np.mean(d**4)
    if m2 == 0.0:
        return math.nan
    g2 = m4 / m2**2 - 3.0
    return float(((n + 1) * g2 + 6.0) * (n - 1) / ((n - 2) * (n - 3)))


def mean_ci(x: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean; needs n >= 2."""
    _check_level(level)
    a = _sample(x, 2, "mean_ci")
    half = scipy.stats.t.ppf(0.5 + level / 2, a.size - 1) * a.std(ddof=1) / math.sqrt(a.size)
    return float(a.mean() - half), float(a.mean() + half)


def std_ci_chi2(x: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Normal-theory (chi-square) interval of the standard deviation; needs n >= 2."""
    _check_level(level)
    a = _sample(x, 2, "std_ci_chi2")
    n, s = a.size, a.std(ddof=1)
    lo_q, hi_q = scipy.stats.chi2.ppf([0.5 + level / 2, 0.5 - level / 2], n - 1)
    return float(s * math.sqrt((n - 1) / lo_q)), float(s * math.sqrt((n - 1) / hi_q))


def std_ci_kurtosis(x: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """Kurtosis-corrected asymptotic interval of the standard deviation (module docstring);
    needs n >= 4. The excess-kurtosis estimate is floored at -2 (its lower bound)."""
    _check_level(level)
    a = _sample(x, 4, "std_ci_kurtosis")
    n, s = a.size, a.std(ddof=1)
    g2 = max(excess_kurtosis(a), -2.0) if s > 0 else 0.0
    var_ln = max(2.0 / (n - 1) + g2 / n, 0.0) / 4.0
    z = scipy.stats.norm.ppf(0.5 + level / 2)
    w = z * math.sqrt(var_ln)
    return float(s * math.exp(-w)), float(s * math.exp(w))


def n_for_std_precision(g2: float, rel_halfwidth: float = 0.01, level: float = 0.95) -> int:
    """Samples for a ``level`` interval of sigma of relative half-width ``rel_halfwidth``,
    n = z^2 (2 + g2) / (4 eps^2) (module docstring), for excess kurtosis ``g2`` (floored at -2)."""
    _check_level(level)
    if not (rel_halfwidth > 0 and math.isfinite(rel_halfwidth)):
        raise ValueError(f"rel_halfwidth must be a positive number, got {rel_halfwidth!r}")
    if not math.isfinite(g2):
        raise ValueError(f"excess kurtosis must be finite, got {g2!r}")
    z = scipy.stats.norm.ppf(0.5 + level / 2)
    return int(math.ceil(z**2 * (2.0 + max(g2, -2.0)) / (4.0 * rel_halfwidth**2)))
