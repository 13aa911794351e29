"""Angle tolerances from the analytic sensitivities: first-order uncertainty against a Monte
Carlo, and a per-contact tolerance budget for target accuracies of the WSLs and the BO period.

Error model. That of ``angle_errors``: each contact angle is off by an independent error uniform
in +-t_j (t_j the contact's *tolerance*, the half-width of the error; the experiment's 2.5 deg
resolution is t = 1.25 deg), folded into (0, 90]. Its standard deviation is
sigma_j = t_j / sqrt(3).
Each Monte Carlo draws one block of unit errors from ``SeedSequence(seed)``.

First order. For a quantity Q with angle gradient g_j = dQ/d alpha_j (``analysis.sensitivity``),
sigma_Q = sqrt(sum_j g_j^2 sigma_j^2). This is the linear (delta-method) propagation; it holds
while the response is linear over the error range. It fails when (i) two modes come close and
exchange character (an avoided crossing: the tracked mode is then a mixture and the modal-sum
denominators lambda_r - lambda_s are small), (ii) the WSL label or the dominant BO pair jumps to
another mode (``track_wsl`` MAC drops, ``bloch.bo_from_modes`` picks another pair), or
(iii) the curvature of Eq. (2) matters: beta(alpha) is stationary at 90 deg, so a 90 deg contact
has zero first-order effect and only a second-order shift of the mean, and beta varies steeply at
5-15 deg, where a degree is a sizeable fraction of the angle. ``first_order_vs_mc`` measures where
this happens by sampling the same error model with eigen-decompositions only.

Budget. A target is a half-width T on Q (relative to Q or absolute) to be met with coverage
factor k (k = 2: about 95 % of chains for a near-Gaussian sum), i.e. sigma_Q <= T / k, with
sum_j g_j^2 t_j^2 / 3 = (T / k)^2. Two allocations:

* ``equal``: one tolerance for every contact, t = sqrt(3) (T/k) / ||g||;
* ``sensitivity_weighted`` (the default): t_j proportional to |g_j|^(-2/3). This is the
  allocation that minimises the total setting effort sum_j 1/t_j (the usual reciprocal cost
  model: halving a tolerance doubles the effort of setting that angle) under the variance
  constraint: the Lagrange condition 1/t_j^2 = 2 mu g_j^2 t_j / 3 gives t_j^3 g_j^2 = const.
  Contacts that barely matter (90 deg contacts, contacts far from the mode) get loose tolerances,
  the few dominant ones tight ones, and no contact is asked for more precision than the target
  needs. Equal tolerances are reported alongside: an experimenter with one setting precision for
  all contacts needs the equal value.

Each tolerance is capped at ``max_tolerance_deg``, at half the contact's angle (an error of
the angle's size folds through 0, outside Eq. 2) and at the range over which first order holds
(``linear_range_deg``, from ``first_order_vs_mc``) when ``budget_check`` shows the budget
without it missing a target: the weighted allocation grants loose tolerances to contacts with
small first-order effect, and these can reach errors where the dominant BO pair changes (the
Fig. 5 linear design then keeps only 90 % of chains within +-5 % of T_B instead of 95 %). Capped contacts leave more of the variance to the others (water filling). For several targets at once, a contact's tolerance is the smallest
over the targets, which meets every target (each constraint only tightens as t_j shrinks).
``budget_check`` samples the allocated tolerances to confirm the coverage.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Mapping, Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import NDArray

from ..analysis.sensitivity import angle_gradients
from ..analysis.wsl import WSLCriteria
from ..physics.chain import ChainFactory
from ..physics.excitation import Excitation
from .angle_errors import misset_angles, uniform_errors
from .misset_chains import sample_quantities

__all__ = ["Allocation", "ALLOCATIONS", "Target", "first_order_sigma", "sample_quantities", "FirstOrderComparison",
           "first_order_vs_mc", "linear_range_deg", "allocate", "tolerance_budget", "budget_check",
           "ToleranceSettings", "ToleranceStudy", "tolerance_study"]

Allocation = Literal["equal", "sensitivity_weighted"]
ALLOCATIONS: tuple[str, ...] = ("equal", "sensitivity_weighted")
#: a tracked WSL whose shape overlaps the nominal one by less than this MAC has swapped label
MAC_SWAP = 0.5


@dataclass(frozen=True)
class Target:
    """Half-width of the accepted band of a quantity: ``relative`` (fraction of the nominal
    value) or ``absolute`` (quantity units), met with coverage factor ``coverage``."""

    quantity: str
    half_width: float
    relative: bool
    coverage: float = 2.0

    def absolute_half_width(self, nominal: float) -> float:
        return self.half_width * abs(nominal) if self.relative else self.half_width

    @classmethod
    def from_config(cls, quantity: str, cfg: Mapping[str, float], coverage: float) -> "Target":
        keys = set(cfg) & {"relative", "absolute"}
        if len(keys) != 1:
            raise ValueError(f"sensitivity.budgets.<scene>.targets.{quantity}: give exactly one of "
                             f"'relative' or 'absolute', got {dict(cfg)!r}")
        key = keys.pop()
        v = float(cfg[key])
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"sensitivity.budgets.<scene>.targets.{quantity}.{key} must be > 0, got {v!r}")
        return cls(quantity, v, key == "relative", float(coverage))


def first_order_sigma(gradient: NDArray[np.float64], sigma_deg: float | NDArray[np.float64]
                      ) -> NDArray[np.float64]:
    """sigma_Q = sqrt(sum_j g_j^2 sigma_j^2) for gradients (Q, N-1) per degree and per-contact
    angle sigma (deg, scalar or (N-1,))."""
    g = np.atleast_2d(np.asarray(gradient, float))
    s = np.broadcast_to(np.asarray(sigma_deg, float), g.shape[1:])
    return np.sqrt((g**2 * s**2).sum(axis=1))


def _std_error_of_std(x: NDArray[np.float64]) -> float:
    """Standard error of the sample standard deviation, s sqrt((kappa - 1) / (4 n)) with the
    sample kurtosis kappa (exact to first order for any distribution with a fourth moment)."""
    x = np.asarray(x, float)
    d = x - x.mean()
    m2 = float(np.mean(d**2))
    if m2 == 0:
        return 0.0
    kappa = float(np.mean(d**4)) / m2**2
    return math.sqrt(m2 * x.size / (x.size - 1)) * math.sqrt(max(kappa - 1.0, 0.0) / (4 * x.size))


def _swap_fraction(samples: pd.DataFrame, quantity: str) -> float:
    if quantity.startswith("WSL"):
        return float((samples[f"{quantity.split('_')[0]}_mac"] < MAC_SWAP).mean())
    if quantity.startswith("bo_"):
        return float(samples["bo_pair_changed"].mean())
    return 0.0


@dataclass(frozen=True)
class FirstOrderComparison:
    """The numbers of :func:`first_order_vs_mc` (config ``sensitivity.monte_carlo``): the angle
    sigmas compared (``sigmas_deg``, deg), the ``n_samples`` chains drawn from
    ``SeedSequence(seed)`` at each sigma (the same draws for every sigma), and ``agree_rel``, the
    relative difference of Monte Carlo and first-order sigma that still counts as agreement."""

    sigmas_deg: tuple[float, ...]
    n_samples: int
    seed: int
    agree_rel: float = 0.1


def first_order_vs_mc(table: pd.DataFrame, angles_deg: Sequence[float], factory: ChainFactory,
                      quantities: Sequence[str], comparison: FirstOrderComparison,
                      criteria: WSLCriteria = WSLCriteria(), bo_excitation: Excitation | None = None) -> pd.DataFrame:
    """First-order sigma of each quantity against the Monte Carlo sigma at the same angle sigma
    (errors uniform in +-sqrt(3) sigma, independent per contact), one row per (quantity, sigma);
    the sigmas, samples, seed and ``agree_rel`` are those of ``comparison``, the chains built by
    ``factory`` (:func:`sample_quantities`).

    Columns: quantity, sigma_deg, half_width_deg, nominal, first_order_sigma, mc_sigma,
    mc_sigma_se (standard error of the MC sigma), linear_sigma_same_draws (sigma of the
    first-order prediction Q0 + sum_j g_j e_j on the very chains sampled: free of sampling
    noise in the comparison), nonlinear_rms (rms of Q - that prediction: zero for a linear
    response, so nonlinear_rms / mc_sigma measures the breakdown directly), mc_mean_shift (MC
    mean minus nominal: the second-order bias the first order misses), ratio (mc_sigma /
    first_order_sigma),
    agree (1 if |ratio - 1| <= agree_rel + 2 mc_sigma_se / mc_sigma), swap_fraction (share of
    chains whose tracked WSL has MAC < 0.5 with the nominal shape, or whose dominant BO pair
    changed), n_samples.
    """
    sigmas_deg, n_samples, seed, agree_rel = (comparison.sigmas_deg, comparison.n_samples, comparison.seed,
                                              comparison.agree_rel)
    qs, nominal, grad = angle_gradients(table, quantities)
    base = np.asarray(angles_deg, float)
    if grad.shape[1] != base.size:
        raise ValueError(f"sensitivity table has {grad.shape[1]} contacts, the chain {base.size}")
    rows = []
    for sigma in sigmas_deg:
        hw = math.sqrt(3.0) * float(sigma)
        if hw >= base.min():
            raise ValueError(f"sensitivity.monte_carlo.sigmas_deg: sigma {sigma!r} deg gives errors up to "
                             f"{hw:.4g} deg, beyond the smallest angle {base.min():g} deg (a line contact). "
                             "Fix: lower it.")
        # one block of draws from SeedSequence(seed): every sigma reuses them (common random numbers)
        err = uniform_errors(hw, base.size, np.random.SeedSequence(int(seed)), n_samples)
        smp = sample_quantities(base, factory, err, qs, criteria, bo_excitation)
        fo = first_order_sigma(grad, float(sigma))
        eff = misset_angles(base, err) - base[None, :]  # the errors the chains carry
        for q, q0, s1, g in zip(qs, nominal, fo, grad):
            x = smp[q].to_numpy(float)
            lin = q0 + eff @ g  # the first-order prediction of each sampled chain
            sd = float(np.std(x, ddof=1))
            se = _std_error_of_std(x)
            ratio = sd / s1 if s1 > 0 else float("nan")
            rows.append({"quantity": q, "sigma_deg": float(sigma), "half_width_deg": hw, "nominal": q0,
                         "first_order_sigma": float(s1), "mc_sigma": sd, "mc_sigma_se": se,
                         "linear_sigma_same_draws": float(np.std(lin, ddof=1)),
                         "nonlinear_rms": float(np.sqrt(np.mean((x - lin) ** 2))),
                         "mc_mean_shift": float(x.mean() - q0), "ratio": ratio,
                         "agree": int(abs(ratio - 1.0) <= agree_rel + 2 * se / sd) if sd > 0 else 0,
                         "swap_fraction": _swap_fraction(smp, q), "n_samples": int(n_samples)})
    return pd.DataFrame(rows)


def linear_range_deg(comparison: pd.DataFrame, quantities: Sequence[str]) -> float:
    """The largest error half-width (deg) over which first order holds for every quantity:
    sqrt(3) x the largest sigma up to which every row of ``first_order_vs_mc`` agrees."""
    ok = []
    for q in quantities:
        d = comparison[comparison["quantity"] == q].sort_values("sigma_deg")
        if d.empty:
            raise ValueError(f"no first-order vs Monte Carlo rows for {q!r}")
        bad = np.flatnonzero(d["agree"].to_numpy() == 0)
        n_ok = int(bad[0]) if bad.size else len(d)
        if n_ok == 0:
            raise ValueError(f"{q}: first order and Monte Carlo disagree already at sigma = "
                             f"{d['sigma_deg'].iloc[0]:g} deg. Fix: add smaller sensitivity.monte_carlo.sigmas_deg.")
        ok.append(float(d["sigma_deg"].iloc[n_ok - 1]))
    return math.sqrt(3.0) * min(ok)


def allocate(gradient: NDArray[np.float64], sigma_target: float, cap_deg: NDArray[np.float64],
             allocation: Allocation = "sensitivity_weighted") -> NDArray[np.float64]:
    """Tolerances t_j (deg, half-widths of uniform errors) with sum_j g_j^2 t_j^2 / 3 =
    sigma_target^2, each at most cap_j (module docstring). If even the caps meet the target,
    the caps are returned (the quantity then needs no more than they give)."""
    g = np.abs(np.asarray(gradient, float))
    cap = np.asarray(cap_deg, float)
    if not (math.isfinite(sigma_target) and sigma_target > 0):
        raise ValueError(f"target sigma must be > 0, got {sigma_target!r}")
    if allocation not in ALLOCATIONS:
        raise ValueError(f"sensitivity.allocation must be one of {ALLOCATIONS}, got {allocation!r}")

    def var(t: NDArray[np.float64]) -> float:
        return float((g**2 * t**2).sum() / 3.0)

    if var(cap) <= sigma_target**2:
        return cap.copy()
    if allocation == "equal":
        shape = np.ones_like(g)
    else:
        with np.errstate(divide="ignore"):
            shape = np.where(g > 0, g ** (-2.0 / 3.0), np.inf)

    def tol(log_lam: float) -> NDArray[np.float64]:
        return np.minimum(cap, math.exp(log_lam) * shape)

    # var(tol(.)) rises monotonically from 0 to var(cap) > target: one root in log lambda
    lo, hi = -200.0, 200.0
    log_lam = scipy.optimize.brentq(lambda x: math.log(var(tol(x)) + 1e-300) - 2 * math.log(sigma_target), lo, hi,
                     xtol=1e-12, rtol=1e-14, maxiter=500)
    return tol(log_lam)


def tolerance_budget(table: pd.DataFrame, angles_deg: Sequence[float], targets: Sequence[Target],
                     max_tolerance_deg: float, allocation: Allocation = "sensitivity_weighted",
                     linear_range: float | None = None) -> pd.DataFrame:
    """Per-contact tolerances for each target and for all targets together (quantity ``all``).

    Columns: quantity, contact, angle_deg, derivative (per deg), nominal, target_half_width
    (quantity units), coverage, target_sigma (= half-width / coverage), variance_share (g_j^2 /
    sum g^2: each contact's share of the variance at equal angle errors), rank (1 = dominant),
    tolerance_deg (allocated half-width), tolerance_equal_deg (the one tolerance for all contacts
    that meets the target, capped likewise), allocation, sigma_at_tolerance (first-order sigma of
    the quantity with the combined tolerances: at most the target sigma), cap_deg (the cap:
    ``max_tolerance_deg``, half the angle, and ``linear_range`` (deg, from ``linear_range_deg``)
    if given, so that no tolerance reaches where first order stops holding).
    """
    angles = np.asarray(angles_deg, float)
    cap = np.minimum(float(max_tolerance_deg), 0.5 * angles)
    if linear_range is not None:
        cap = np.minimum(cap, float(linear_range))
    qs, nominal, grad = angle_gradients(table, [t.quantity for t in targets])
    rows, tols = [], []
    for t, q0, g in zip(targets, nominal, grad):
        half = t.absolute_half_width(q0)
        st = half / t.coverage
        tol = allocate(g, st, cap, allocation)
        teq = allocate(g, st, cap, "equal")
        tols.append(tol)
        share = g**2 / (g**2).sum() if np.any(g) else np.zeros_like(g)
        rank = np.empty(g.size, int)
        rank[np.argsort(-share, kind="stable")] = np.arange(1, g.size + 1)
        for j in range(g.size):
            rows.append({"quantity": t.quantity, "contact": j + 1, "angle_deg": angles[j], "derivative": g[j],
                         "nominal": q0, "target_half_width": half, "coverage": t.coverage, "target_sigma": st,
                         "variance_share": share[j], "rank": int(rank[j]), "tolerance_deg": tol[j],
                         "tolerance_equal_deg": teq[j], "allocation": allocation})
    combined = np.min(np.vstack(tols), axis=0)
    sig = {t.quantity: float(s) for t, s in zip(targets, first_order_sigma(grad, combined / math.sqrt(3.0)))}
    for j in range(angles.size):
        rows.append({"quantity": "all", "contact": j + 1, "angle_deg": angles[j], "tolerance_deg": combined[j],
                     "tolerance_equal_deg": float(np.min([r["tolerance_equal_deg"] for r in rows
                                                          if r["contact"] == j + 1 and r["quantity"] != "all"])),
                     "allocation": allocation})
    out = pd.DataFrame(rows)
    out["sigma_at_tolerance"] = out["quantity"].map(sig)
    out["cap_deg"] = np.tile(cap, len(targets) + 1)
    return out


def budget_check(budget: pd.DataFrame, targets: Sequence[Target], angles_deg: Sequence[float],
                 factory: ChainFactory, n_samples: int, seed: int, criteria: WSLCriteria = WSLCriteria(),
                 bo_excitation: Excitation | None = None) -> pd.DataFrame:
    """Monte Carlo of the combined budget (errors uniform in +-tolerance_deg of the ``all``
    rows, and in +-tolerance_equal_deg for the equal allocation; ``n_samples`` chains built by
    ``factory`` from ``SeedSequence(seed)``, one block for both allocations): per target and
    allocation, the MC sigma, the first-order sigma and the share of chains inside the target band."""
    angles = np.asarray(angles_deg, float)
    comb = budget[budget["quantity"] == "all"].sort_values("contact")
    qs = [t.quantity for t in targets]
    rows = []
    for name, col in (("allocated", "tolerance_deg"), ("equal", "tolerance_equal_deg")):
        tol = comb[col].to_numpy(float)
        err = uniform_errors(tol, tol.size, np.random.SeedSequence(int(seed)), n_samples)  # one block, both allocations
        smp = sample_quantities(angles, factory, err, qs, criteria, bo_excitation)
        for t in targets:
            q0 = float(budget.loc[budget["quantity"] == t.quantity, "nominal"].iloc[0])
            g = budget.loc[budget["quantity"] == t.quantity].sort_values("contact")["derivative"].to_numpy(float)
            x = smp[t.quantity].to_numpy(float)
            half = t.absolute_half_width(q0)
            rows.append({"quantity": t.quantity, "tolerances": name, "nominal": q0, "target_half_width": half,
                         "coverage": t.coverage, "first_order_sigma": float(first_order_sigma(g, tol / math.sqrt(3.0))[0]),
                         "mc_sigma": float(np.std(x, ddof=1)), "mc_sigma_se": _std_error_of_std(x),
                         "mc_fraction_within_target": float(np.mean(np.abs(x - q0) <= half)),
                         "n_samples": int(n_samples)})
    return pd.DataFrame(rows)


def _misses(check: pd.DataFrame, n_samples: int) -> bool:
    """True if the allocated tolerances keep fewer chains inside a target than the coverage
    promises for a Gaussian sum, erf(k / sqrt 2) (95.4 % for k = 2), by more than two binomial
    standard errors of the Monte Carlo."""
    a = check[check["tolerances"] == "allocated"]
    p = np.array([math.erf(k / math.sqrt(2.0)) for k in a["coverage"]])
    se = np.sqrt(p * (1 - p) / n_samples)
    return bool(np.any(a["mc_fraction_within_target"].to_numpy() < p - 2 * se))


@dataclass(frozen=True)
class ToleranceStudy:
    """The three tables of one scene's tolerance study and the range where first order holds."""

    comparison: pd.DataFrame  # first_order_vs_mc
    budget: pd.DataFrame  # tolerance_budget
    check: pd.DataFrame  # budget_check
    linear_range_deg: float


@dataclass(frozen=True)
class ToleranceSettings:
    """The numbers of one tolerance study (config ``sensitivity.monte_carlo`` and ``.budget``):
    the angle sigmas of the first-order-vs-Monte-Carlo comparison, its samples and seed, the
    relative agreement that counts as "first order holds", the largest tolerance the budget may
    give, the allocation, and the samples and seed of the budget's Monte Carlo check."""

    sigmas_deg: tuple[float, ...]
    mc_samples: int
    mc_seed: int
    agree_rel: float
    max_tolerance_deg: float
    allocation: Allocation
    check_samples: int
    check_seed: int

    @property
    def comparison(self) -> FirstOrderComparison:
        """The first-order vs Monte Carlo part, as :func:`first_order_vs_mc` takes it."""
        return FirstOrderComparison(self.sigmas_deg, self.mc_samples, self.mc_seed, self.agree_rel)


def tolerance_study(table: pd.DataFrame, angles_deg: Sequence[float], targets: Sequence[Target],
                    extra_quantities: Sequence[str], settings: ToleranceSettings, factory: ChainFactory,
                    criteria: WSLCriteria = WSLCriteria(), bo_excitation: Excitation | None = None) -> ToleranceStudy:
    """First order vs Monte Carlo for the targets and ``extra_quantities``, the budget and its
    Monte Carlo check; if the check misses a target's coverage, the budget again with every
    tolerance capped at the first-order range (``linear_range_deg``), and its check."""
    st = settings
    qs = list(dict.fromkeys([t.quantity for t in targets] + list(extra_quantities)))
    cmp = first_order_vs_mc(table, angles_deg, factory, qs, st.comparison, criteria, bo_excitation)
    lin = linear_range_deg(cmp, [t.quantity for t in targets])
    budget = tolerance_budget(table, angles_deg, targets, st.max_tolerance_deg, st.allocation)
    check = budget_check(budget, targets, angles_deg, factory, st.check_samples, st.check_seed, criteria, bo_excitation)
    if _misses(check, st.check_samples):  # loose tolerances reached the nonlinear range: cap them there
        budget = tolerance_budget(table, angles_deg, targets, st.max_tolerance_deg, st.allocation, lin)
        check = budget_check(budget, targets, angles_deg, factory, st.check_samples, st.check_seed, criteria,
                             bo_excitation)
    budget["linear_cap_applied"] = int(bool(np.any(budget["cap_deg"] <= lin)))
    return ToleranceStudy(cmp, budget, check, lin)
