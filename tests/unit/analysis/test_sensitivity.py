"""Analytic sensitivities (granular_wsl.analysis.sensitivity) against central finite
differences of chains rebuilt from scratch through Eq. (2) (``chain.build_chain``), on the
paper's chain and on the designed `linear` chain (Fig. 5)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from helpers.fig5_fits import fitted_spec

from granular_wsl.analysis.sensitivity import (
    PARAMETERS,
    beta_complex,
    bo_pair,
    dbeta_dalpha,
    sensitivity_table,
    wsl_modes,
)
from granular_wsl.physics.chain import build_chain, local_band_edges
from granular_wsl.physics.contact import hertz_beta
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import design_angles


def _quantities(angles, mat: Material, F0: float, bnd: Boundary, idx: dict[str, int],
                pair: tuple[int, int] | None) -> dict[str, float]:
    """Every quantity of the sensitivity table, computed directly from a rebuilt chain; modes
    are taken by the nominal chain's indices (a step of 1e-4 crosses no mode)."""
    ch = build_chain("fd", angles, mat, F0, bnd)
    modes = eigenmodes(ch)
    n = np.arange(1, ch.n_particles + 1)
    out = {}
    for label, i in idx.items():
        out[f"{label}_freq_hz"] = float(modes.freq_hz[i])
        out[f"{label}_centre_particle"] = float((n * modes.shapes[:, i] ** 2).sum())
    e = local_band_edges(ch)
    cell = e["is_unit_cell"] == 1.0
    for name in ("f_a", "f_b", "f_c"):
        for c, f in enumerate(e[f"{name}_hz"][cell], start=1):
            out[f"{name}_cell{c}_hz"] = float(f)
    if pair is not None:
        out["bo_period_s"] = 1.0 / float(modes.freq_hz[pair[1]] - modes.freq_hz[pair[0]])
        for tag, i in zip(("low", "high"), pair):
            out[f"bo_{tag}_freq_hz"] = float(modes.freq_hz[i])
            out[f"bo_{tag}_centre_particle"] = float((n * modes.shapes[:, i] ** 2).sum())
    return out


def _fd_table(angles, mat, F0, bnd, idx, pair, rel=2e-5):
    """{(quantity, parameter, contact): central difference} with relative step ``rel``
    (1e-4 deg for angles); a 90 deg contact is left out (it cannot be stepped past 90: see
    test_ninety_degree_contacts_are_stationary)."""
    base = dict(angles=np.asarray(angles, float), mat=mat, F0=F0, bnd=bnd)

    def shifted(name, j, s):
        b = dict(base)
        if name == "angle_deg":
            a = b["angles"].copy()
            a[j] += s
            b["angles"] = a
        elif name == "precompression_N":
            b["F0"] = F0 + s
        elif name in ("youngs_modulus", "poisson_ratio", "density"):
            b["mat"] = replace(mat, **{name: getattr(mat, name) + s})
        elif name == "k_actuator_N_per_m":
            b["bnd"] = replace(bnd, k_actuator=bnd.k_actuator + s)
        else:
            b["bnd"] = replace(bnd, k_wall=bnd.k_wall + s)
        return _quantities(b["angles"], b["mat"], b["F0"], b["bnd"], idx, pair)

    nominal = {"precompression_N": F0, "youngs_modulus": mat.youngs_modulus,
               "poisson_ratio": mat.poisson_ratio, "density": mat.density,
               "k_actuator_N_per_m": bnd.k_actuator, "k_wall_N_per_m": bnd.k_wall}
    out = {}
    for name in PARAMETERS:
        cases = [(j, 1e-4) for j in range(len(angles)) if angles[j] < 90.0] if name == "angle_deg" \
            else [(None, rel * nominal[name])]
        for j, h in cases:
            plus, minus = shifted(name, j, h), shifted(name, j, -h)
            for q in plus:
                out[(q, name, None if j is None else j + 1)] = (plus[q] - minus[q]) / (2 * h)
    return out


WORST: list = []


def _compare(table, fd, pscale):
    """Largest |analytic - FD| / (|FD| + floor) over the rows, floor = 1e-3 |Q| / p_scale
    (p_scale: 1 deg for angles, the nominal value otherwise): a relative error of the
    derivative, except for derivatives whose effect is below 1e-3 of Q per unit (or per
    unit relative) change of the parameter, e.g. angles far from a localised mode, where
    central differences carry round-off ~ 1e-16 |Q| / h."""
    worst, matched = 0.0, 0
    for r in table.itertuples():
        key = (r.quantity, r.parameter, None if pd.isna(r.contact) else int(r.contact))
        if key not in fd:
            continue
        matched += 1
        floor = 1e-3 * abs(r.value) / pscale[r.parameter]
        err = abs(r.derivative - fd[key]) / (abs(fd[key]) + floor)
        if err > worst:
            worst, WORST[:] = err, [key, r.derivative, fd[key]]
    return worst, matched


@pytest.fixture(scope="module")
def setup(config, material):
    return dict(mat=material, F0=float(config["precompression_N"]),
                bnd=Boundary.from_config(config["boundary"]))


def _check_chain(angles, setup, f_bo):
    ch = build_chain("c", angles, setup["mat"], setup["F0"], setup["bnd"])
    modes = eigenmodes(ch)
    idx = wsl_modes(ch, modes)
    exc = GaussianPulse(1.0, f_bo if f_bo is not None else float(modes.freq_hz[idx["WSL1"]]), 8.2e-4)
    pair = bo_pair(ch, exc)
    table = sensitivity_table(ch, setup["mat"], bo_excitation=exc)
    fd = _fd_table(angles, setup["mat"], setup["F0"], setup["bnd"], idx, pair)
    pscale = {"angle_deg": 1.0, "precompression_N": setup["F0"], "youngs_modulus": setup["mat"].youngs_modulus,
              "poisson_ratio": setup["mat"].poisson_ratio, "density": setup["mat"].density,
              "k_actuator_N_per_m": setup["bnd"].k_actuator, "k_wall_N_per_m": setup["bnd"].k_wall}
    worst, matched = _compare(table, fd, pscale)
    assert matched == len(fd)  # every FD has its analytic twin: all rows but the 90-degree contacts
    n_q, n_90 = table.quantity.nunique(), int(np.sum(np.asarray(angles) == 90.0))
    assert matched == n_q * (len(angles) - n_90 + len(PARAMETERS) - 1)
    return table, worst


def test_gradients_match_finite_differences_paper_chain(config, setup):
    # Central differences with h = 1e-4 deg (2e-5 relative for the globals): truncation
    # ~ h^2 |Q'''/Q'| and round-off ~ 1e-16 |Q| / h stay near 1e-7 (measured worst 1.3e-7 on
    # the paper chain, 5e-8 on the design; a 5x larger global step gives 3.6e-7 on the design,
    # the h^2 scaling of truncation). 1e-6 keeps a margin, yet an error in any term of the
    # perturbation formulas (a factor 2/3, a sign, a missing boundary term) fails by orders.
    table, worst = _check_chain(config["chains"]["paper"]["angles_deg"], setup, None)
    assert {"WSL1_freq_hz", "WSL2_freq_hz", "WSL3_freq_hz", "bo_period_s",
            "WSL1_centre_particle", "f_b_cell4_hz"} <= set(table.quantity)
    assert worst < 1e-6, WORST


def test_gradients_match_finite_differences_designed_chain(config, setup):
    # The Fig. 5 `linear` design, built from config through granular_wsl.design; same bound.
    # It has no WSL under the pipeline's criteria (its BO at 18 kHz rides extended modes), so
    # the BO pair's frequencies and centres stand in for the localisation.
    spec = fitted_spec(config, "linear")  # the fit of rule design_fit (tests/helpers/fig5_fits.py)
    angles = design_angles(spec, setup["mat"], setup["F0"])
    table, worst = _check_chain(list(angles), setup, 18000.0)
    assert "bo_period_s" in set(table.quantity)
    assert worst < 1e-6, WORST


@pytest.mark.parametrize("model", ["approx", "exact"])
@pytest.mark.parametrize("alpha", [5.0, 7.5, 15.0, 40.0, 60.0, 89.0])
def test_dbeta_dalpha_matches_finite_difference_of_eq2(material, model, alpha):
    # Richardson-extrapolated central difference of contact.hertz_beta: error O(h^4) ~ 1e-12
    # relative at h = 1e-3 deg; the 'exact' model's root finder (rtol 4 eps) adds ~1e-16/h.
    def cd(h):
        return (hertz_beta(alpha + h, material, model) - hertz_beta(alpha - h, material, model)) / (2 * h)

    fd = (4 * cd(1e-3) - cd(2e-3)) / 3
    assert dbeta_dalpha(alpha, material, model) == pytest.approx(fd, rel=1e-8)


def test_complex_beta_is_eq2(material):
    for a in (5.0, 40.0, 90.0):
        assert beta_complex(a, material).real == pytest.approx(hertz_beta(a, material), rel=1e-14)


def test_ninety_degree_contacts_are_stationary(config, setup):
    # beta(90 - e) - beta(90) is O(e^2) (the fold beta(90 + e) = beta(90 - e) with beta smooth):
    # the one-sided difference shrinks tenfold with the step, and the analytic slope is zero.
    mat = setup["mat"]
    d = [(hertz_beta(90.0 - h, mat) - hertz_beta(90.0, mat)) / h for h in (1e-2, 1e-3)]
    assert abs(d[1]) == pytest.approx(abs(d[0]) / 10, rel=1e-2)
    assert abs(dbeta_dalpha(90.0, mat)) < 1e-12 * abs(dbeta_dalpha(40.0, mat))
    ch = build_chain("p", config["chains"]["paper"]["angles_deg"], mat, setup["F0"], setup["bnd"])
    t = sensitivity_table(ch, mat)
    a = t[(t.parameter == "angle_deg") & (t.quantity == "WSL1_freq_hz")]
    at90 = a[np.asarray(ch.angles_deg)[a.contact.to_numpy(int) - 1] == 90.0]
    assert np.all(np.abs(at90.derivative) < 1e-12 * a.derivative.abs().max())


def test_table_contract(config, setup):
    ch = build_chain("p", config["chains"]["paper"]["angles_deg"], setup["mat"], setup["F0"], setup["bnd"])
    t = sensitivity_table(ch, setup["mat"], bo_excitation=GaussianPulse(1.0, 20000.0, 8.2e-4))
    assert list(t.columns) == ["quantity", "parameter", "contact", "value", "derivative"]
    assert set(t.parameter) == set(PARAMETERS)
    ang = t[t.parameter == "angle_deg"]
    assert ang.contact.notna().all() and t[t.parameter != "angle_deg"].contact.isna().all()
    # one row per (quantity, parameter, contact): 20 angle rows + 6 globals per quantity
    assert (t.groupby("quantity").size() == 26).all()
    assert not t.duplicated(["quantity", "parameter", "contact"]).any()
