"""The Fig. 5 designs as the full design searches of config.yaml choose them (rule design_fit,
results/tables/design_fit_<design>.csv): regression pins of our own output, for the tests that
need a fitted design without running its search. tests/workflow/test_every_rule.py checks that
the pipeline's fit returns these on grids around them."""
from __future__ import annotations

from granular_wsl.studies.design import DesignSpec

#: searched keys of each fitted design, as chosen by its search (the least-mismatch feasible row)
FITTED = {
    "linear": {"graded_contacts": "odd", "soft_angle_deg": 90.0, "f_b_start_hz": 20000.0, "f_b_end_hz": 19000.0},
    "quadratic": {"graded_contacts": "odd", "soft_angle_deg": 40.0, "f_b_start_hz": 22000.0,
                  "f_b_mid_hz": 19000.0, "f_b_end_hz": 21000.0},
    "quadratic_soft90": {"graded_contacts": "even", "f_b_start_hz": 20000.0, "f_b_mid_hz": 17500.0,
                         "f_b_end_hz": 20500.0},
    # select: {in_band_at_wall: true, hold: [graded_contacts, soft_angle_deg, f_b_start_hz]} on linear
    "linear_inband": {"graded_contacts": "odd", "soft_angle_deg": 90.0, "f_b_start_hz": 20000.0,
                      "f_b_end_hz": 17750.0},
}


def fitted_spec(config: dict, name: str) -> DesignSpec:
    """The design ``name`` of config.yaml with its fitted keys from :data:`FITTED`."""
    from granular_wsl.pipeline.design_config import fit_source, fitted_keys, resolve_design
    from granular_wsl.studies.design_fit import apply_fit

    settings = resolve_design(config["designs"], name)
    src = fit_source(config["designs"], name)
    if src is not None:
        keys = fitted_keys(config["designs"], name)
        settings = apply_fit(settings, {"design": src, "fitted_keys": " ".join(keys), **FITTED[src],
                                        **dict.fromkeys(("fitted_to", "fit_objective", "mismatch", "loc_first_particle",
                                                         "loc_last_particle", "bo_period_s",
                                                         "bo_period_uncertainty_s"), None)}, name)
    return DesignSpec.from_config(name, settings)
