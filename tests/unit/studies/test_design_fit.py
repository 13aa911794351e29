"""Fits of the Fig. 5 designs (granular_wsl.studies.design_fit): where a design's parameters come
from, selection of the fitted design from a search table, refusal of a key given twice."""
from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest

from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import design_search_table
from granular_wsl.pipeline.design_config import design_problems, fit_source, fitted_keys, resolve_design, search_source
from granular_wsl.studies.design_fit import apply_fit, design_fit_row, design_source, fit_columns, select_fit

SEARCH = {"graded_contacts": ["even", "odd"], "soft_angle_deg": [90.0, 40.0],
          "f_b_start_hz": [19e3, 21e3, 250.0], "f_b_end_hz": [17e3, 2e4, 250.0], "f_center_hz": 18e3}
DESIGNS = {
    "lin": {"profile": "linear", "paper_claim": "linear", "angle_resolution_deg": None, "search": SEARCH},
    "lin_band": {"based_on": "lin", "select": {"in_band_at_wall": True}},
    "lin_r03": {"based_on": "lin", "angle_resolution_deg": 0.3},
    "hand": {"profile": "linear", "f_b_start_hz": 2e4, "f_b_end_hz": 1.9e4, "graded_contacts": "odd"},
}


def table() -> pd.DataFrame:
    """A search table: rows 0-4 in grid order; row 1 infeasible (no mismatch), rows 2 and 4 tie."""
    return pd.DataFrame({
        "design": "lin", "profile": "linear", "graded_contacts": ["odd", "odd", "even", "odd", "odd"],
        "soft_angle_deg": [90, 90, 90, 90, 40], "f_b_start_hz": [2e4, 2e4, 2e4, 2e4, 2e4],
        "f_b_end_hz": [1.9e4, 1.8e4, 1.8e4, 1.775e4, 1.7e4], "feasible": [1, 0, 1, 1, 1],
        "mismatch": [0.05, np.nan, 0.5, 2.8, 0.5], "in_band_last_particle": [np.nan, np.nan, 14.0, 20.0, 20.0],
        "in_band_first_particle": [np.nan, np.nan, 14.0, 18.0, 16.0], "loc_first_particle": [10, 9, 9, 10, 9],
        "loc_last_particle": 21, "bo_period_s": [2.436e-3, 2e-3, 2.2e-3, 2.08e-3, 2.3e-3],
        "bo_period_uncertainty_s": 1e-4, "bo_period_eigen_s": 2.4e-3, "f_center_hz": 18e3})


def test_least_mismatch_among_feasible_first_on_a_tie() -> None:
    best, n = select_fit(table(), "lin")
    assert best.name == 0 and n == 4
    t = table()
    t.loc[0, "feasible"] = 0  # now rows 2 and 4 tie at 0.5: the first in grid order wins
    best, n = select_fit(t, "lin")
    assert best.name == 2 and n == 3


def test_constrained_selection_and_held_keys() -> None:
    best, n = select_fit(table(), "lin_band", {"in_band_at_wall": True}, n_contacts=20)
    assert best.name == 4 and n == 2  # rows 3, 4 have f_c in band at the wall (particle 20)
    best, n = select_fit(table(), "lin_band", {"in_band_at_wall": True, "hold": ["soft_angle_deg"]},
                         20, held={"soft_angle_deg": 90.0})
    assert best.name == 3 and n == 1
    with pytest.raises(ValueError, match=r"designs\.lin_band\.select: none of the feasible designs"):
        select_fit(table(), "lin_band", {"in_band_at_wall": True}, 20, held={"graded_contacts": "even"})


def test_no_feasible_row_names_the_design() -> None:
    t = table().assign(feasible=0)
    with pytest.raises(ValueError, match=r"designs\.lin: none of the 5 designs of the search is feasible"):
        select_fit(t, "lin")
    with pytest.raises(ValueError, match=r"designs\.lin: the search table has no mismatch column"):
        select_fit(table().drop(columns="mismatch"), "lin")


def test_sources_of_the_keys() -> None:
    assert fit_source(DESIGNS, "lin") == "lin" and fit_source(DESIGNS, "lin_r03") == "lin"
    assert fit_source(DESIGNS, "lin_band") == "lin_band" and search_source(DESIGNS, "lin_band") == "lin"
    assert fit_source(DESIGNS, "hand") is None and fitted_keys(DESIGNS, "hand") == ()
    assert fitted_keys(DESIGNS, "lin_r03") == ("graded_contacts", "soft_angle_deg", "f_b_start_hz", "f_b_end_hz")
    # a fitted design resolves without its searched keys; one by hand needs them
    assert resolve_design(DESIGNS, "lin_r03") == {"profile": "linear", "paper_claim": "linear",
                                                  "angle_resolution_deg": 0.3}
    with pytest.raises(ValueError, match=r"designs\.h: needs profile, f_b_start_hz, f_b_end_hz"):
        resolve_design({"h": {"profile": "linear", "f_b_start_hz": 2e4}}, "h")
    assert design_problems(DESIGNS) == []


@pytest.mark.parametrize("name, key, says", [
    ("lin", "f_b_end_hz", "its search: block fits it"),
    ("lin", "graded_contacts", "its search: block fits it"),
    ("lin_r03", "soft_angle_deg", "it takes soft_angle_deg from the fit of designs.lin"),
    ("lin_band", "f_b_start_hz", "it selects f_b_start_hz from designs.lin.search"),
])
def test_a_searched_key_given_by_hand_is_refused(name: str, key: str, says: str) -> None:
    d = copy.deepcopy(DESIGNS)
    d[name][key] = "odd" if key == "graded_contacts" else 19000.0
    (msg,) = design_problems(d)
    assert msg.startswith(f"designs.{name}.{key}: given") and says in msg and "Fix: remove" in msg


def test_other_refusals() -> None:
    d = copy.deepcopy(DESIGNS)
    d["orphan"] = {"profile": "linear", "select": {"in_band_at_wall": True}}
    d["lin"].pop("paper_claim")
    d["held"] = {"based_on": "hand", "select": {"hold": ["f_b_start_hz"]}}
    msg = " | ".join(design_problems(d))
    assert "designs.orphan.select: a selection needs a search" in msg
    assert "designs.lin: a fit needs paper_claim" in msg
    assert "designs.held.select" in msg


def test_apply_fit_fills_and_refuses() -> None:
    row = {"design": "lin", "fitted_keys": "graded_contacts soft_angle_deg f_b_start_hz f_b_end_hz",
           "graded_contacts": "odd", "soft_angle_deg": 90, "f_b_start_hz": 20000, "f_b_end_hz": 19000,
           "fitted_to": "linear", "fit_objective": "least mismatch", "mismatch": 0.05, "loc_first_particle": 10,
           "loc_last_particle": 21, "bo_period_s": 2.436e-3, "bo_period_uncertainty_s": 1.1e-4}
    out = apply_fit(resolve_design(DESIGNS, "lin_r03"), row, "lin_r03")
    assert (out["graded_contacts"], out["soft_angle_deg"], out["f_b_start_hz"], out["f_b_end_hz"]) == \
        ("odd", 90.0, 20000.0, 19000.0)
    cols = fit_columns(out)
    assert cols["fitted_to"] == "linear" and cols["fit_bo_period_s"] == 2.436e-3
    assert "angles rounded to 0.3 deg" in cols["not_in_fit"] and "nonlinear Hertz" in cols["not_in_fit"]
    assert fit_columns(apply_fit(resolve_design(DESIGNS, "lin"), row, "lin"), nonlinear=False)["not_in_fit"] == ""
    band = fit_columns(apply_fit(resolve_design(DESIGNS, "lin_band"), row, "lin_band"), nonlinear=False)
    assert band["not_in_fit"].startswith("a constrained selection ({'in_band_at_wall': True})")
    assert fit_columns(resolve_design(DESIGNS, "hand"))["fitted_to"] == ""
    assert design_source(out) == ("a fit to the paper's claims: data_ref/fig5_claims.csv row 'linear', "
                                  "results/tables/design_fit_lin.csv; angles then rounded to 0.3 deg (not in the fit)")
    assert design_source(resolve_design(DESIGNS, "hand")) == "given in config.yaml"
    with pytest.raises(ValueError, match=r"designs\.x\.f_b_end_hz: given in the config and fitted"):
        apply_fit({"f_b_end_hz": 1.8e4}, row, "x")


def test_design_fit_row_carries_claim_and_grid() -> None:
    claim = pd.Series({"loc_first_particle": 10, "loc_last_particle": 21, "bo_period_s": 2.43e-3})
    keys = fitted_keys(DESIGNS, "lin")
    row = design_fit_row("lin", resolve_design(DESIGNS, "lin"), table(), claim, keys, "lin")
    assert row["fitted_to"] == "linear" and row["f_b_end_hz"] == 1.9e4 and row["mismatch"] == 0.05
    assert (row["n_grid"], row["n_feasible"], row["n_eligible"]) == (5, 4, 4)
    assert (row["paper_loc_first"], row["paper_loc_last"], row["paper_bo_period_s"]) == (10, 21, 2.43e-3)
    assert "data_ref/fig5_claims.csv row 'linear'" in row["fit_objective"]
    band = design_fit_row("lin_band", resolve_design(DESIGNS, "lin_band"), table(), claim, keys, "lin")
    assert band["f_b_end_hz"] == 1.7e4 and "wall-end unit cell" in band["fit_objective"]


def test_search_ignores_config_values_of_searched_keys() -> None:
    """The search table of a design without f_b values equals that of one with other values:
    every grid point sets every searched key (two points, linearised chain, about a second)."""
    mat = Material(density=2187.0, youngs_modulus=7.2e10, poisson_ratio=0.17, radius=9e-3, height=18e-3)
    bnd = Boundary(k_actuator=4.2e7, k_wall=1.5e8)
    search = {"graded_contacts": ["odd"], "soft_angle_deg": [90.0], "f_b_start_hz": [2e4, 2e4, 250.0],
              "f_b_end_hz": [1.875e4, 1.9e4, 250.0], "f_center_hz": 18e3, "fwhm_s": 8.2e-4, "duration_s": 0.02,
              "dt_s": 1e-5, "fraction": 0.9}
    cfg = {"profile": "linear", "search": search}
    a = design_search_table("lin", cfg, mat, 100.0, bnd, 0.0125, "approx")
    b = design_search_table("lin", {**cfg, "f_b_start_hz": 1.7e4, "f_b_end_hz": 1.6e4, "graded_contacts": "even",
                                    "soft_angle_deg": 60.0}, mat, 100.0, bnd, 0.0125, "approx")
    assert len(a) == 2 and (a["feasible"] == 1).all()
    pd.testing.assert_frame_equal(a, b)
