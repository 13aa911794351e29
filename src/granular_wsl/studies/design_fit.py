"""Where the parameters of a Fig. 5 design come from: the config, or a fit to the paper's claims.

A design with a ``search:`` block is a fit: rule design_search evaluates every design of its
grid on the linearised chain (``design.design_search_table``), and rule design_fit picks the
feasible row of least mismatch to the design's row of data_ref/fig5_claims.csv
(:func:`select_fit`) and writes it to results/tables/design_fit_<name>.csv. The searched keys
(graded_contacts, the f_b profile parameters, soft_angle_deg when searched) are then not in
the config: rule design_chain reads them from that file (:func:`apply_fit`). A design
``based_on`` a fitted design inherits the fitted values; one with a ``select:`` block is a
constrained selection from its parent's search table (e.g. the best design with f_c inside
the local optical band at the wall end). A design without either gives every value in the
config, as before. Giving a fitted key by hand as well is refused (``pipeline.design_config.design_problems``).

What a fit does not use is reported beside it (:func:`not_in_fit`): the angle rounding of
designs based on it, and the nonlinear Hertz contacts of the BO scenes (the fit evaluates the
linearised chain, exact angles).
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import pandas as pd

PROFILE_KEYS: dict[str, tuple[str, ...]] = {"linear": ("f_b_start_hz", "f_b_end_hz"),
                                             "quadratic": ("f_b_start_hz", "f_b_mid_hz", "f_b_end_hz")}
#: constraints a ``select:`` block may set, each a sentence for the fit's objective
CONSTRAINTS = {"in_band_at_wall": "the search's f_c inside the local optical band (Eq. 6) of the wall-end unit cell"}
#: the mismatch minimised by the fit (``design.claim_mismatch``), in words
OBJECTIVE = ("least |first - paper| + |last - paper| + |T_B / T_B,paper - 1| / 0.05 (particles) to "
             "data_ref/fig5_claims.csv row {claim!r} ({first}-{last}, T_B = {period:.4g} s), linearised chain, "
             "exact angles, among the {n} feasible designs of designs.{root}.search")


def searched_keys(search: Mapping[str, Any], profile: str) -> tuple[str, ...]:
    """The design keys a ``search:`` block fits: graded_contacts, soft_angle_deg when searched,
    and the profile's f_b parameters."""
    if profile not in PROFILE_KEYS:
        raise ValueError(f"designs.<name>.profile must be one of {tuple(PROFILE_KEYS)}, got {profile!r}")
    return ("graded_contacts",) + (("soft_angle_deg",) if "soft_angle_deg" in search else ()) + PROFILE_KEYS[profile]


def search_axes(search: Mapping[str, Any], profile: str) -> dict[str, Any]:
    """Grid axes of a ``designs.<name>.search`` block: graded_contacts, soft_angle_deg (optional
    list) and each profile parameter's [min, max, step]."""
    axes: dict[str, Any] = {"graded_contacts": list(search["graded_contacts"])}
    if "soft_angle_deg" in search:
        axes["soft_angle_deg"] = [float(a) for a in search["soft_angle_deg"]]
    keys = ["f_b_start_hz", "f_b_end_hz"] + (["f_b_mid_hz"] if profile == "quadratic" else [])
    for k in keys:
        if k not in search:
            raise ValueError(f"designs.<name>.search.{k} is required for profile {profile!r} "
                             "as [min, max, step] in Hz")
        lo, hi, step = (float(x) for x in search[k])
        if not (hi >= lo and step > 0):
            raise ValueError(f"designs.<name>.search.{k}: got {search[k]!r}; need min <= max, step > 0")
        axes[k] = np.round(np.arange(lo, hi + step / 2, step), 6)
    return axes


def seed_problem(seed: int, screen_seed: int) -> str | None:
    """Why the evaluation ``seed`` and the ``screen_seed`` of a robust-design study
    (``studies.robust_design``) cannot be used together (the same draws would choose the design and
    measure its gain), or None; the config check and the study both ask here."""
    if int(seed) != int(screen_seed):
        return None
    return (f"the screening seed (screen_seed) equals the evaluation seed (seed), both {seed!r}; the gain would be "
            "measured on the draws that chose the design. Fix: give them different values.")


def select_fit(table: pd.DataFrame, name: str, select: Mapping[str, Any] | None = None,
               n_contacts: int = 20, held: Mapping[str, Any] | None = None) -> tuple[pd.Series, int]:
    """The chosen row of a design search table: least ``mismatch`` among the feasible rows (the
    first in grid order on a tie) that meet the ``select`` constraints; and how many rows did.

    ``in_band_at_wall: true`` keeps the rows whose last in-band unit cell is the wall-end one
    (``in_band_last_particle`` = n_contacts, the centre particle 2c of cell c = n_contacts / 2);
    ``held`` ({key: value}, the parent's fitted values of ``select["hold"]``) keeps the rows with
    those values.
    """
    if "mismatch" not in table:
        raise ValueError(f"designs.{name}: the search table has no mismatch column (no paper claim to fit). "
                         f"Fix: set designs.{name}.paper_claim to a row of data_ref/fig5_claims.csv.")
    ok = table[(table["feasible"] == 1) & np.isfinite(table["mismatch"])]
    if ok.empty:
        raise ValueError(f"designs.{name}: none of the {len(table)} designs of the search is feasible, so there "
                         f"is nothing to fit. Fix: widen the grid of the search designs.{name} selects from.")
    select = dict(select or {})
    for key in select:
        if key not in CONSTRAINTS and key != "hold":
            raise ValueError(f"designs.{name}.select.{key}: unknown constraint; known: {sorted(CONSTRAINTS)}, hold")
    if select.get("in_band_at_wall"):
        ok = ok[ok["in_band_last_particle"] == n_contacts]
    for key, value in (held or {}).items():
        ok = ok[ok[key] == value] if isinstance(value, str) else ok[np.isclose(ok[key].astype(float), float(value))]
    if ok.empty:
        raise ValueError(f"designs.{name}.select: none of the feasible designs of the search meets {select}"
                         + (f" with {dict(held or {})}" if held else "") + ". Fix: widen the search's grid or "
                         "drop a constraint.")
    return ok.loc[ok["mismatch"].idxmin()], len(ok)


def design_fit_row(name: str, settings: Mapping[str, Any], table: pd.DataFrame, claim: Any,
                   keys: tuple[str, ...], root: str, parent_fit: pd.DataFrame | None = None) -> dict[str, Any]:
    """The one row of results/tables/design_fit_<name>.csv: the chosen parameters (``keys``),
    the claim they were fitted to, the linearised chain's range and BO period with uncertainty,
    the mismatch, and the grid's size (``table``: results/tables/design_search_<root>.csv;
    ``parent_fit``: the based_on design's fit, whose ``select.hold`` keys are kept)."""
    select = settings.get("select") or {}
    hold = list(select.get("hold") or [])
    if hold and parent_fit is None:
        raise ValueError(f"designs.{name}.select.hold needs the fit of the design it is based_on")
    held = {k: parent_fit.iloc[0][k] for k in hold} if hold else None
    best, n_eligible = select_fit(table, name, select, int(settings.get("n_contacts", 20)), held)
    n_feasible = int((table["feasible"] == 1).sum())
    objective = OBJECTIVE.format(claim=settings["paper_claim"], first=int(claim.loc_first_particle),
                                 last=int(claim.loc_last_particle), period=float(claim.bo_period_s),
                                 n=n_feasible, root=root)
    if any(select.get(k) for k in CONSTRAINTS):
        objective += ", subject to " + "; ".join(CONSTRAINTS[k] for k in CONSTRAINTS if select.get(k))
    if held:
        objective += f", with {', '.join(hold)} held at the fit of designs.{parent_fit.iloc[0]['design']}"
    row: dict[str, Any] = {"design": name, "fitted_to": settings["paper_claim"], "fit_objective": objective,
                           "search_design": root, "fitted_keys": " ".join(keys), "profile": settings["profile"]}
    row.update({k: best[k] for k in ("graded_contacts", "soft_angle_deg", *PROFILE_KEYS[settings["profile"]])})
    row.update({k: best[k] for k in ("mismatch", "loc_first_particle", "loc_last_particle", "bo_period_s",
                                     "bo_period_uncertainty_s", "bo_period_eigen_s", "in_band_first_particle",
                                     "in_band_last_particle", "f_center_hz")})
    row.update({"paper_loc_first": int(claim.loc_first_particle), "paper_loc_last": int(claim.loc_last_particle),
                "paper_bo_period_s": float(claim.bo_period_s), "n_grid": len(table), "n_feasible": n_feasible,
                "n_eligible": n_eligible, "evaluation": "linearised chain (analysis.bloch.modal_response), exact angles"})
    return row


def apply_fit(settings: Mapping[str, Any], fit: pd.DataFrame | Mapping[str, Any], name: str) -> dict[str, Any]:
    """``settings`` (a design's resolved config) with the fitted keys of ``fit`` (the one row of a
    design_fit table) filled in; a key given in both is refused."""
    row = fit.iloc[0] if isinstance(fit, pd.DataFrame) else fit
    out = dict(settings)
    for k in str(row["fitted_keys"]).split():
        if k in out:
            raise ValueError(f"designs.{name}.{k}: given in the config and fitted (design {row['design']!r}). "
                             f"Fix: remove designs.{name}.{k}.")
        out[k] = str(row[k]) if k == "graded_contacts" else float(row[k])
    out["fit"] = {k: row[k] for k in ("design", "fitted_to", "fit_objective", "mismatch", "loc_first_particle",
                                      "loc_last_particle", "bo_period_s", "bo_period_uncertainty_s")}
    return out


def not_in_fit(settings: Mapping[str, Any], nonlinear: bool = True) -> str:
    """What a row built from a fitted design used that its fit did not: a selection constraint,
    angle rounding, the nonlinear Hertz contacts of a simulation ('' for a design given by hand)."""
    if "fit" not in settings:
        return ""
    out = []
    if settings.get("select"):
        out.append(f"a constrained selection ({dict(settings['select'])}), not the claim's least-mismatch design")
    res = settings.get("angle_resolution_deg")
    if res is not None and not (isinstance(res, float) and math.isnan(res)):
        out.append(f"angles rounded to {float(res):g} deg (the fit used exact angles)")
    if nonlinear:
        out.append("nonlinear Hertz contacts (the fit used the linearised chain)")
    return "; ".join(out)


def fit_columns(settings: Mapping[str, Any], nonlinear: bool = True) -> dict[str, Any]:
    """Columns of the BO table on a design's fit: the claim it was fitted to, the objective, the
    fit's own (linearised, exact-angle) range and period, and what the row used that the fit did not."""
    fit = settings.get("fit")
    if fit is None:
        return {"fitted_to": "", "fit_design": "", "fit_objective": "given in config.yaml (no fit)",
                "fit_mismatch": np.nan, "fit_loc_first_particle": np.nan, "fit_loc_last_particle": np.nan,
                "fit_bo_period_s": np.nan, "fit_bo_period_uncertainty_s": np.nan, "not_in_fit": ""}
    return {"fitted_to": fit["fitted_to"], "fit_design": fit["design"], "fit_objective": fit["fit_objective"],
            "fit_mismatch": float(fit["mismatch"]), "fit_loc_first_particle": float(fit["loc_first_particle"]),
            "fit_loc_last_particle": float(fit["loc_last_particle"]), "fit_bo_period_s": float(fit["bo_period_s"]),
            "fit_bo_period_uncertainty_s": float(fit["bo_period_uncertainty_s"]),
            "not_in_fit": not_in_fit(settings, nonlinear)}


def design_source(settings: Mapping[str, Any]) -> str:
    """Where a design chain's parameters come from, for its chain table: a fit to the paper's
    claims (which claim, which fit file, and a rounding the fit did not use) or the config."""
    fit = settings.get("fit")
    if fit is None:
        return "given in config.yaml"
    out = (f"a fit to the paper's claims: data_ref/fig5_claims.csv row {fit['fitted_to']!r}, "
           f"results/tables/design_fit_{fit['design']}.csv")
    res = settings.get("angle_resolution_deg")
    return out + (f"; angles then rounded to {float(res):g} deg (not in the fit)" if res is not None else "")

