"""Robust Fig. 5 design: the design whose BO period and localisation range stay closest to the
paper's claim once its angles are rounded to a resolution r and set with errors of that size.

Error model. A design's exact angles (``design.design_angles``) are rounded to multiples of r
(``design.round_angles``: a deterministic error), then each contact is set with an independent
error uniform in +-r/2 (the machinist's reading error at resolution r; variance r^2/12), folded
into (0, 90] (``angle_errors``; one block of draws from ``SeedSequence(seed)``, the same unit
draws for every design and resolution: common random numbers).

Objective. The expected squared mismatch to the claim, in the units of ``design.claim_mismatch``
(one particle of range costs as much as ``period_weight`` = 5 % of T_B):

  J = [(T_r - T*)^2 + sum_j (dT/d alpha_j)^2 r^2/12] / (w T*)^2
      + (first_r - first*)^2 + (last_r - last*)^2
      + sum_j [(dc_lo/d alpha_j)^2 + (dc_hi/d alpha_j)^2] r^2/12.

T_r, first_r, last_r are the rounded chain's own values (computed, not linearised: the rounding
error is known exactly once the design is fixed); the setting errors enter through the analytic
first-order gradients at the rounded angles (those of ``analysis.sensitivity``, ``robust_chain.pair_gradients``), the
delta-method variance. T is the eigenmode BO period of the dominant pair (``bloch.bo_from_modes``,
the ``bo_period_eigen_s`` of the design search). The localisation range is integer-valued, so it
has no gradient: its spread is represented by that of the energy centres c_lo, c_hi of the two
modes of the BO pair (smooth; the energy of the response sits in these modes), and the range
itself enters only through the rounded chain's nominal value. The Monte Carlo
(``robust_chain.monte_carlo``) measures the integer range directly.

Selection (``select_robust``). Candidates: the feasible rows of the design search, optionally
with a finer local grid around the current fit (``refine_rows``); those whose rounded chain meets
the claim itself are ranked by J, and the best few distinct rounded chains are screened by a
small Monte Carlo on draws of their own: the least Monte Carlo J wins. ``robust_design_study``
then compares it with the current fit on the same evaluation draws (``paired_gain``).

Where first order fails. The Fig. 5 designs' graded contacts sit at 3-7 deg, where beta(alpha)
of Eq. (2) is steep: +-1.25 deg (r = 2.5 deg) is a fifth to a third of the angle, the response is
far from linear and the dominant BO pair can change (``studies.tolerance`` docstring); the
result table reports the first-order sigma beside the sampled one so the reader sees where.

The linear-chain machinery (closed-form time-averaged energy, tabulated pulse, gradients,
Monte Carlo) is in ``studies.robust_chain``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..physics.linear import eigenmodes
from .design import DesignSpec, design_angles, round_angles
from .design_fit import seed_problem
from .robust_chain import (
    ChainSetup,
    PulseTransform,
    StackMetrics,
    bo_pair,
    chain_metrics,
    chain_metrics_stack,
    mean_particle_energy,
    monte_carlo,
    pair_gradients,
    pair_gradients_stack,
    rounded_design_angles,
    setting_variance,
)
from .angle_errors import uniform_errors

__all__ = ["Claim", "DESIGN_KEYS", "ROLES", "RobustDesignSettings", "RobustScreen", "RobustStudy",
           "robust_objective", "meets_claim", "sample_mismatch", "objective_table", "refine_rows", "fit_row", "summarise", "paired_gain", "select_robust",
           "robust_design_study",
           # re-exported from studies.robust_chain
           "ChainSetup", "PulseTransform", "StackMetrics", "bo_pair", "chain_metrics", "chain_metrics_stack",
           "mean_particle_energy", "monte_carlo", "pair_gradients", "pair_gradients_stack", "setting_variance"]

DESIGN_KEYS = ("graded_contacts", "soft_angle_deg", "f_b_start_hz", "f_b_mid_hz", "f_b_end_hz")


@dataclass(frozen=True)
class Claim:
    """The paper's Fig. 5 claim (a row of data_ref/fig5_claims.csv)."""

    loc_first: int
    loc_last: int
    bo_period_s: float
    period_weight: float = 0.05  # relative T_B error worth one particle of range

    @classmethod
    def from_row(cls, row: Any, period_weight: float = 0.05) -> "Claim":
        return cls(int(row.loc_first_particle), int(row.loc_last_particle), float(row.bo_period_s),
                   float(period_weight))


def robust_objective(metrics: Mapping[str, float], variance: Mapping[str, float], claim: Claim) -> dict[str, float]:
    """The objective J of the module docstring, with its period and range parts."""
    scale = (claim.period_weight * claim.bo_period_s) ** 2
    j_t = ((metrics["bo_period_s"] - claim.bo_period_s) ** 2 + variance["var_bo_period_s2"]) / scale
    j_r = ((metrics["loc_first_particle"] - claim.loc_first) ** 2 + (metrics["loc_last_particle"] - claim.loc_last) ** 2
           + variance["var_bo_low_centre"] + variance["var_bo_high_centre"])
    return {"objective": j_t + j_r, "objective_period": j_t, "objective_range": j_r}


def meets_claim(metrics: Mapping[str, float], claim: Claim) -> bool:
    """The chain's own localisation range equals the claim and its T_B is within
    ``period_weight`` (5 %) of the claimed one."""
    return (metrics["loc_first_particle"] == claim.loc_first and metrics["loc_last_particle"] == claim.loc_last
            and abs(metrics["bo_period_s"] / claim.bo_period_s - 1.0) <= claim.period_weight)


def sample_mismatch(samples: pd.DataFrame, claim: Claim) -> NDArray[np.float64]:
    """Squared claim mismatch of each sampled chain, the quantity J is the mean of:
    ((T - T*)/(w T*))^2 + (first - first*)^2 + (last - last*)^2."""
    T = samples["bo_period_s"].to_numpy(float)
    return (((T - claim.bo_period_s) / (claim.period_weight * claim.bo_period_s)) ** 2
            + (samples["loc_first_particle"].to_numpy(float) - claim.loc_first) ** 2
            + (samples["loc_last_particle"].to_numpy(float) - claim.loc_last) ** 2)


def _spec_of_row(base: DesignSpec, row: Mapping[str, Any]) -> DesignSpec:
    kw = {k: row[k] for k in DESIGN_KEYS if k in row and not (isinstance(row[k], float) and math.isnan(row[k]))}
    for k in ("soft_angle_deg", "f_b_start_hz", "f_b_mid_hz", "f_b_end_hz"):
        if k in kw:
            kw[k] = float(kw[k])
    return replace(base, **kw, angle_resolution_deg=None)


def objective_table(search: pd.DataFrame, base: DesignSpec, setup: ChainSetup, claim: Claim,
                    resolutions_deg: Sequence[float]) -> pd.DataFrame:
    """J of every feasible row of a design search table at each resolution (one row per
    (design, resolution)): the rounded chain's metrics, the first-order variances and J.

    The rounded chains of a resolution are evaluated together (``chain_metrics_stack``,
    ``pair_gradients_stack``), each distinct rounded chain once: many rows round to the same
    angles."""
    ok = search[search["feasible"] == 1] if "feasible" in search else search
    if ok.empty:
        raise ValueError(f"design search table of {base.name!r} has no feasible row (column 'feasible' == 1)")
    records = list(zip(ok.index, ok.to_dict("records")))
    angles = rounded_design_angles([_spec_of_row(base, r) for _, r in records], setup.material, setup.precompression_N,
                                   setup.model, [float(x) for x in resolutions_deg])
    # a refinement point the contact law cannot realise is left out
    realised = [(idx, r, a) for (idx, r), a in zip(records, angles) if not isinstance(a, ValueError)]
    results: dict[float, tuple[NDArray[np.int64], StackMetrics, NDArray[np.float64], NDArray[np.float64]]] = {}
    for res in resolutions_deg:
        rounded = np.array([a[float(res)] for _, _, a in realised])
        unique, which = np.unique(rounded, axis=0, return_inverse=True)
        met = chain_metrics_stack(unique, setup)
        var = (pair_gradients_stack(met, unique, setup) ** 2).sum(axis=2) * float(res) ** 2 / 12.0
        results[float(res)] = (which.ravel(), met, var, rounded)
    rows = []
    for k, (idx, r, _) in enumerate(realised):
        for res in resolutions_deg:
            which, met_all, var_all, rounded = results[float(res)]
            u = int(which[k])
            met = met_all.row(u)
            var = {"var_bo_period_s2": float(var_all[u, 0]), "var_bo_low_centre": float(var_all[u, 1]),
                   "var_bo_high_centre": float(var_all[u, 2])}
            rows.append({"search_row": int(idx), "source": r.get("source", "grid"),
                         **{key: r[key] for key in DESIGN_KEYS if key in r},
                         "resolution_deg": float(res), "search_mismatch": float(r.get("mismatch", np.nan)),
                         **met, **var, **robust_objective(met, var, claim),
                         "meets_claim_nominal": int(meets_claim(met, claim)), "min_angle_deg": float(rounded[k].min())})
    return pd.DataFrame(rows)


def refine_rows(search: pd.DataFrame, span_hz: float, points: int) -> pd.DataFrame:
    """The search table with a finer local grid around the current fit appended (``source`` =
    'refine', ``mismatch`` NaN): each profile parameter of the fit (f_b_start_hz, f_b_end_hz and,
    for a quadratic design, f_b_mid_hz) on ``points`` values across +-``span_hz``, its
    graded_contacts and soft_angle_deg kept. Rounding makes the rounded chain a piecewise-
    constant function of the profile, so a grid finer than the search's finds rounded chains
    the search steps over."""
    import itertools

    if points < 1 or not span_hz >= 0:
        raise ValueError(f"sensitivity.robust_design.refine: need points >= 1 and span_hz >= 0, got "
                         f"points={points!r}, span_hz={span_hz!r}")
    fit = fit_row(search)
    keys = [k for k in ("f_b_start_hz", "f_b_mid_hz", "f_b_end_hz") if k in search and not pd.isna(fit[k])]
    offsets = np.linspace(-span_hz, span_hz, int(points)) if points > 1 else np.zeros(1)
    rows = []
    for off in itertools.product(offsets, repeat=len(keys)):
        row = {k: fit[k] for k in ("design", "profile", "graded_contacts", "soft_angle_deg") if k in search}
        row.update({k: float(fit[k]) + float(o) for k, o in zip(keys, off)})
        rows.append({**row, "feasible": 1, "mismatch": np.nan, "source": "refine"})
    grid = search.assign(source="grid")
    extra = pd.DataFrame(rows, index=pd.RangeIndex(int(grid.index.max()) + 1, int(grid.index.max()) + 1 + len(rows)))
    return pd.concat([grid, extra])


def fit_row(search: pd.DataFrame) -> pd.Series:
    """The current fit: the feasible search row of least mismatch to the claim."""
    if "mismatch" not in search or not (search["feasible"] == 1).any():
        raise ValueError("design search table needs feasible rows with a 'mismatch' column (a design with a "
                         "paper_claim). Fix: give the design a paper_claim and rerun design_search.")
    ok = search[search["feasible"] == 1]
    return ok.loc[ok["mismatch"].idxmin()]


def _in_tol(x: NDArray[np.float64], claim: Claim) -> NDArray[np.bool_]:
    return np.abs(np.asarray(x) / claim.bo_period_s - 1.0) <= claim.period_weight


def summarise(samples: pd.DataFrame, claim: Claim) -> dict[str, float]:
    """Distribution of T_B and of the localisation range over the samples, with standard errors
    (binomial for fractions; the sample kurtosis formula s sqrt((kappa - 1)/(4 n)) for the std)."""
    T = samples["bo_period_s"].to_numpy(float)
    n = T.size
    d = T - T.mean()
    m2 = float(np.mean(d**2))
    kappa = float(np.mean(d**4)) / m2**2 if m2 > 0 else 1.0
    sd = float(np.std(T, ddof=1)) if n > 1 else 0.0
    first = samples["loc_first_particle"].to_numpy(float)
    last = samples["loc_last_particle"].to_numpy(float)
    out = {"n_samples": float(n), "bo_period_mean_s": float(T.mean()), "bo_period_mean_se_s": sd / math.sqrt(n),
           "bo_period_std_s": sd, "bo_period_std_se_s": sd * math.sqrt(max(kappa - 1.0, 0.0) / (4 * n)),
           "bo_period_rms_error_s": float(np.sqrt(np.mean((T - claim.bo_period_s) ** 2)))}
    for key, hit in (("frac_period_within_5pct", _in_tol(T, claim)), ("frac_loc_first_claim", first == claim.loc_first),
                     ("frac_loc_last_claim", last == claim.loc_last),
                     ("frac_range_claim", (first == claim.loc_first) & (last == claim.loc_last)),
                     ("frac_all_claim", _in_tol(T, claim) & (first == claim.loc_first) & (last == claim.loc_last))):
        p = float(np.mean(hit))
        out[key], out[key + "_se"] = p, math.sqrt(p * (1 - p) / n)
    out.update({"loc_first_median": float(np.median(first)), "loc_last_median": float(np.median(last)),
                "loc_first_iqr": float(np.subtract(*np.percentile(first, [75, 25]))),
                "loc_last_iqr": float(np.subtract(*np.percentile(last, [75, 25]))),
                "frac_bo_pair_changed": float(np.mean(samples["bo_pair_changed"])) if "bo_pair_changed" in samples
                else float("nan")})
    return out


def paired_gain(ref: pd.DataFrame, new: pd.DataFrame, claim: Claim, n_boot: int, seed: int) -> dict[str, float]:
    """Gain of ``new`` over ``ref`` on the same error draws (paired samples), each with a
    paired-bootstrap standard error over ``n_boot`` resamples of the draws:

    * gain_std_ratio: std(T_B) of ref / of new (> 1: the new design scatters less);
    * gain_rms_ratio: rms(T_B - T*) of ref / of new (scatter and offset from the claim);
    * gain_period_fraction: share of chains with T_B within +-5 % of T*, new minus ref;
    * gain_claim_fraction: share meeting the whole claim (T_B within 5 % and the range equal),
      new minus ref;
    * gain_objective_ratio: the Monte Carlo J (mean squared claim mismatch, ``sample_mismatch``)
      of ref / of new."""
    if len(ref) != len(new):
        raise ValueError(f"paired_gain: {len(ref)} reference samples but {len(new)} new ones (same draws needed)")
    Tr, Tn = ref["bo_period_s"].to_numpy(float), new["bo_period_s"].to_numpy(float)

    def hits(smp: pd.DataFrame) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        t = _in_tol(smp["bo_period_s"], claim)
        rng_ok = (smp["loc_first_particle"].to_numpy() == claim.loc_first) & \
            (smp["loc_last_particle"].to_numpy() == claim.loc_last)
        return t.astype(float), (t & rng_ok).astype(float)

    (tr, ar), (tn, an) = hits(ref), hits(new)
    jr, jn = sample_mismatch(ref, claim), sample_mismatch(new, claim)

    def ratio(a: float, b: float) -> float:
        return a / b if b > 0 else float("inf")

    def stats(i: NDArray[np.int64]) -> list[float]:
        return [ratio(float(np.std(Tr[i])), float(np.std(Tn[i]))),
                ratio(math.sqrt(np.mean((Tr[i] - claim.bo_period_s) ** 2)),
                      math.sqrt(np.mean((Tn[i] - claim.bo_period_s) ** 2))),
                float(np.mean(tn[i]) - np.mean(tr[i])), float(np.mean(an[i]) - np.mean(ar[i])),
                ratio(float(np.mean(jr[i])), float(np.mean(jn[i])))]

    names = ["gain_std_ratio", "gain_rms_ratio", "gain_period_fraction", "gain_claim_fraction", "gain_objective_ratio"]
    full = stats(np.arange(Tr.size))
    rng = np.random.default_rng(int(seed))
    boot = np.array([stats(rng.integers(0, Tr.size, Tr.size)) for _ in range(int(n_boot))])
    out: dict[str, float] = {}
    for k, name in enumerate(names):
        out[name] = full[k]
        out[name + "_se"] = float(np.std(boot[:, k], ddof=1))
    return out


def _angles(base: DesignSpec, row: Mapping[str, Any], setup: ChainSetup, resolution_deg: float | None
            ) -> NDArray[np.float64]:
    ang = design_angles(_spec_of_row(base, row), setup.material, setup.precompression_N, setup.model, rounded=False)
    return ang if resolution_deg is None else round_angles(ang, float(resolution_deg))


@dataclass(frozen=True)
class RobustScreen:
    """The Monte Carlo screen of ``select_robust`` (config ``sensitivity.robust_design``
    ``screen_top_k``, ``screen_samples``, ``screen_seed``): the ``top_k`` candidates of least
    first-order J, each sampled on ``samples`` chains of errors drawn from ``SeedSequence(seed)``
    (draws of its own, not the evaluation's)."""

    top_k: int = 8
    samples: int = 100
    seed: int = 16


def select_robust(obj: pd.DataFrame, search: pd.DataFrame, base: DesignSpec, setup: ChainSetup, claim: Claim,
                  resolution_deg: float, screen: RobustScreen = RobustScreen()) -> tuple[pd.Series, pd.DataFrame]:
    """The robust design at one resolution ``resolution_deg`` (deg), and the screened candidates.

    1. Candidates: the rows whose rounded chain meets the claim itself (``meets_claim``); all
       rows when none does (``meets_claim_nominal`` then 0 in the result).
    2. Rank by the first-order J; distinct rounded chains only (many grid rows round to the
       same angles; the one of least search mismatch stands for them).
    3. The ``screen.top_k`` best are screened by a Monte Carlo of ``screen.samples`` chains drawn
       from ``screen.seed`` (not the draws of the evaluation, which would bias the gain): the
       least Monte Carlo J wins. First order cannot see the integer range change under the
       errors, nor a change of the dominant pair; the screen does.
    """
    top_k, screen_samples, screen_seed = screen.top_k, screen.samples, screen.seed
    o = obj[obj["resolution_deg"] == float(resolution_deg)]
    cand = o[o["meets_claim_nominal"] == 1]
    cand = (cand if not cand.empty else o).sort_values(["objective", "search_mismatch"], kind="stable")
    picked, seen = [], set()
    for _, r in cand.iterrows():
        ang = _angles(base, search.loc[int(r["search_row"])], setup, resolution_deg)
        key = tuple(np.round(ang, 8))
        if key not in seen:
            seen.add(key)
            picked.append((r, ang))
        if len(picked) >= int(top_k):
            break
    err = uniform_errors(0.5 * float(resolution_deg), base.n_contacts, np.random.SeedSequence(int(screen_seed)),
                         screen_samples)
    rows = []
    for r, ang in picked:
        j = sample_mismatch(monte_carlo(ang, err, setup), claim)
        rows.append({**r.to_dict(), "screen_objective_mc": float(j.mean()),
                     "screen_objective_mc_se": float(j.std(ddof=1) / math.sqrt(j.size))})
    screened = pd.DataFrame(rows)
    best = screened.sort_values(["screen_objective_mc", "objective"], kind="stable").iloc[0]
    return best, screened


@dataclass(frozen=True)
class RobustStudy:
    summary: pd.DataFrame  # one row per (resolution, design role): results/tables/robust_design.csv
    objective: pd.DataFrame  # J of every feasible search row at every resolution, screen columns where screened
    samples: pd.DataFrame  # the evaluation Monte Carlo, long format (role, resolution_deg, sample, ...)


ROLES = ("fit_exact", "fit_rounded", "robust")


@dataclass(frozen=True)
class RobustDesignSettings:
    """The numbers of one robust-design study (config ``sensitivity.robust_design``): the angle
    resolutions r (``resolutions_deg``, deg), the evaluation Monte Carlo's ``samples`` chains per
    (design, resolution) and their ``seed`` (the bootstrap uses seed + 1), the candidates' Monte
    Carlo ``screen``, the ``bootstrap`` resamples behind the gain's standard error, and
    ``refine`` ({span_hz, points}: the local grid of ``refine_rows``; None: the search's rows only)."""

    resolutions_deg: tuple[float, ...]
    samples: int
    seed: int
    screen: RobustScreen = RobustScreen()
    bootstrap: int = 200
    refine: Mapping[str, float] | None = None

    @classmethod
    def from_config(cls, robust: Mapping[str, Any]) -> RobustDesignSettings:
        """Config ``sensitivity.robust_design`` (but ``families`` and ``period_weight``, which pick the
        designs and weigh their claim); no number converted, so tables keep the config's types."""
        return cls(resolutions_deg=tuple(robust["resolutions_deg"]), samples=robust["samples"], seed=robust["seed"],
                   screen=RobustScreen(robust["screen_top_k"], robust["screen_samples"], robust["screen_seed"]),
                   bootstrap=robust["bootstrap"], refine=robust.get("refine"))


def robust_design_study(family: str, search: pd.DataFrame, base: DesignSpec, setup: ChainSetup, claim: Claim,
                        settings: RobustDesignSettings) -> RobustStudy:
    """For each resolution r of ``settings.resolutions_deg``: the robust design
    (``select_robust`` with ``settings.screen``), and the Monte Carlo of three designs on the same
    ``settings.samples`` draws (``settings.seed``) of errors uniform in +-r/2: the current fit
    (least search mismatch) at its exact angles (``fit_exact``) and rounded to r (``fit_rounded``,
    the configured <family>_r03/_r25), and the robust design rounded to r (``robust``, with its
    gain over ``fit_rounded``, ``paired_gain`` on ``settings.bootstrap`` resamples). Candidates:
    the feasible rows of the design search and, with ``settings.refine`` ({span_hz, points}),
    ``refine_rows``."""
    st = settings
    resolutions_deg, n_samples, seed, n_boot, refine = st.resolutions_deg, st.samples, st.seed, st.bootstrap, st.refine
    screen_seed = st.screen.seed
    problem = seed_problem(seed, screen_seed)
    if problem:
        raise ValueError(f"robust design: {problem}")
    fit = fit_row(search)
    if refine:
        search = refine_rows(search, float(refine["span_hz"]), int(refine["points"]))
    obj = objective_table(search, base, setup, claim, resolutions_deg)
    rows, samples, screens = [], [], []
    for res in resolutions_deg:
        best, screen = select_robust(obj, search, base, setup, claim, float(res), st.screen)
        screens.append(screen)
        fit_o = obj[(obj["resolution_deg"] == float(res)) & (obj["search_row"] == int(fit.name))].iloc[0]
        err = uniform_errors(0.5 * float(res), base.n_contacts, np.random.SeedSequence(int(seed)), n_samples)
        mc: dict[str, pd.DataFrame] = {}
        for role, row_idx, rounded in (("fit_exact", int(fit.name), False), ("fit_rounded", int(fit.name), True),
                                       ("robust", int(best["search_row"]), True)):
            row = search.loc[row_idx]
            ang = _angles(base, row, setup, float(res) if rounded else None)
            ch = setup.chain(ang)
            modes = eigenmodes(ch)
            met = chain_metrics(ch, setup, modes)
            var = setting_variance(ch, setup, float(res), met, modes)
            mc[role] = monte_carlo(ang, err, setup)
            samples.append(mc[role].assign(family=family, role=role, resolution_deg=float(res)))
            j = sample_mismatch(mc[role], claim)
            out = {"family": family, "design": f"{family}_{role}_r{res:g}", "role": role, "resolution_deg": float(res),
                   "search_row": row_idx, "source": row.get("source", "grid"), **{k: row[k] for k in DESIGN_KEYS if k in row},
                   "min_angle_deg": float(ang.min()), "angles_deg": " ".join(f"{a:.4f}" for a in ang),
                   "claim_loc_first": claim.loc_first, "claim_loc_last": claim.loc_last,
                   "claim_bo_period_s": claim.bo_period_s, "meets_claim_nominal": int(meets_claim(met, claim)),
                   **{f"nominal_{k}": v for k, v in met.items() if not k.startswith("mode_")},
                   "first_order_bo_period_std_s": math.sqrt(var["var_bo_period_s2"]),
                   **robust_objective(met, var, claim), "objective_mc": float(j.mean()),
                   "objective_mc_se": float(j.std(ddof=1) / math.sqrt(j.size)), **summarise(mc[role], claim)}
            if role == "robust":
                out.update(paired_gain(mc["fit_rounded"], mc[role], claim, n_boot, seed + 1))
                out["fit_objective"] = float(fit_o["objective"])
            rows.append(out)
    scr = pd.concat(screens, ignore_index=True)[["search_row", "resolution_deg", "screen_objective_mc",
                                                 "screen_objective_mc_se"]]
    obj = obj.merge(scr, on=["search_row", "resolution_deg"], how="left")
    obj.insert(0, "family", family)
    return RobustStudy(pd.DataFrame(rows), obj, pd.concat(samples, ignore_index=True))
