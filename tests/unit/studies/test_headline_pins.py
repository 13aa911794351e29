"""Headline numbers the README and docs/results.md quote, and config.yaml against data_ref/.

Two kinds of check, labelled at each assert:
* against the paper (data_ref/): within the agreement actually observed;
* regression pins of our own output, tight: they do not say the number is right, only that it
  has not moved. A deliberate change of a result updates the pin and the docs together.
"""
from __future__ import annotations

import numpy as np
import pytest
from helpers.fig5_fits import fitted_spec
from helpers.paper import ROOT, paper

from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import pick_wsl_from_modes, pick_wsl_from_psd
from granular_wsl.integrate import Solver, simulate
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary
from granular_wsl.pipeline.io import read_csv
from granular_wsl.pipeline.config import problem_from_config
from granular_wsl.studies.design import evaluate_design
from granular_wsl.studies.linear_response import ChainSetup


def test_config_states_the_papers_parameters(config):
    # where config.yaml and data_ref/model_parameters.csv both state a value of the paper
    p = read_csv(ROOT / "data_ref" / "model_parameters.csv").set_index("parameter")["value"].astype(float)
    mat, bnd = config["material"], config["boundary"]
    pairs = {"density": mat["density"], "youngs_modulus": mat["youngs_modulus"],
             "poisson_ratio": mat["poisson_ratio"], "radius": mat["radius"], "height": mat["height"],
             "precompression": config["precompression_N"], "k_actuator": bnd["k_actuator_N_per_m"],
             "k_wall": bnd["k_wall_N_per_m"], "sampling_step": config["solver"]["dt_sample_s"],
             "n_particles": config["chains"]["paper"].get("n_particles", len(config["chains"]["paper"]["angles_deg"]) + 1),
             "chirp_f_start": config["scenes"]["chirp"]["excitation"]["f_start_hz"],
             "chirp_f_end": config["scenes"]["chirp"]["excitation"]["f_end_hz"],
             "gmsp_fwhm": config["scenes"]["pulse_wsl1"]["excitation"]["fwhm_s"],
             "max_transmitted_force": config["scenes"]["chirp"]["excitation"]["amplitude"]["max_force_N"]}
    for name, value in pairs.items():
        assert float(value) == pytest.approx(p[name], rel=1e-12), name
    # the damping: config reads the printed 0.0125 ms as 12.5 ms (docs/paper_notes.md 5), exactly x1000
    assert config["damping_tau_s"] == pytest.approx(1000 * p["damping_tau_printed"], rel=1e-12)
    assert config["scenes"]["chirp_tau_printed"]["damping_tau_s"] == pytest.approx(p["damping_tau_printed"], rel=1e-12)


def test_config_states_the_papers_angles(config):
    a = read_csv(ROOT / "data_ref" / "contact_angles.csv").sort_values("contact")
    assert a["contact"].tolist() == list(range(1, 21))
    np.testing.assert_array_equal(np.asarray(config["chains"]["paper"]["angles_deg"], float),
                                  a["angle_deg"].to_numpy(float))
    assert paper().angles_deg == tuple(a["angle_deg"].astype(float))  # what the tests' helper reads


def test_wsl_eigenfrequencies_against_the_paper_and_pinned(paper_chain, paper_wsl):
    got = {p.label: p for p in pick_wsl_from_modes(eigenmodes(paper_chain), local_band_edges(paper_chain))}
    num = paper_wsl[paper_wsl.source == "numerical"].set_index("label")["freq_hz"]
    for label in ("WSL1", "WSL2", "WSL3"):
        # against the paper: 0.10-0.17 % below its four-digit values (README), never above
        dev = got[label].freq_hz / num[label] - 1
        assert -1.8e-3 < dev < -0.9e-3, (label, dev)
    # regression pins of our own output (README table, eigenmodes of Eq. 5), to 0.01 Hz
    assert got["WSL1"].freq_hz == pytest.approx(20387.637, abs=0.01)
    assert got["WSL2"].freq_hz == pytest.approx(18241.904, abs=0.01)
    assert got["WSL3"].freq_hz == pytest.approx(15768.268, abs=0.01)
    assert [got[w].peak_particles for w in ("WSL1", "WSL2", "WSL3")] == [(2, 3), (4, 5), (6, 7)]


@pytest.mark.parametrize("design,first,last,period_s,unc_s", [
    ("linear", 10, 21, 2.43603e-3, 1.11024e-4),     # paper: 10-21, 2.43 ms
    ("quadratic", 7, 15, 1.56085e-3, 4.5580e-5),    # paper: 7-15, 1.56 ms
])
def test_fig5_designs_ranges_and_periods_pinned(config, material, design, first, last, period_s, unc_s):
    # the Fig. 5 designs in the linearised chain (the search's evaluation): these are fits to
    # data_ref/fig5_claims.csv, so agreement with the paper is by construction; the pins hold
    # our own output (README: 2.436 +- 0.111 ms, 1.561 +- 0.046 ms)
    spec = fitted_spec(config, design)  # the fit of rule design_fit (tests/helpers/fig5_fits.py)
    exc = GaussianPulse(3.8e-9, 18000.0, 8.2e-4)
    setup = ChainSetup(material, float(config["precompression_N"]), Boundary.from_config(config["boundary"]), exc,
                       config["damping_tau_s"], 0.03, dt_s=5e-6)
    r = evaluate_design(spec, setup)
    assert (r["loc_first_particle"], r["loc_last_particle"]) == (first, last)
    assert r["bo_period_s"] == pytest.approx(period_s, abs=2e-8)
    assert r["bo_period_uncertainty_s"] == pytest.approx(unc_s, abs=2e-9)
    # the period from the centre of energy and from the mode spacing agree within its uncertainty
    assert abs(r["bo_period_eigen_s"] - r["bo_period_s"]) < r["bo_period_uncertainty_s"]
    # the fit's target (data_ref/fig5_claims.csv): range met exactly, period within its uncertainty
    claim = read_csv(ROOT / "data_ref" / "fig5_claims.csv").set_index("design").loc[design]
    assert (claim["loc_first_particle"], claim["loc_last_particle"]) == (first, last)
    assert abs(r["bo_period_s"] - claim["bo_period_s"]) < r["bo_period_uncertainty_s"]
    assert claim["f_c_hz"] == exc.f_center_hz


def test_printed_tau_gives_no_wsl_peak():
    # the paper's printed tau = 0.0125 ms (Q ~ 1.6 at 20 kHz): the chirp then shows no WSL at
    # all; with 12.5 ms the same run shows all three (test_simulation_psd)
    chain, exc, model = problem_from_config(ROOT / "config.yaml", "chirp_tau_printed").at(0.04, 0.02)
    assert model.damping_tau_s == pytest.approx(1.25e-5)
    sim = simulate(chain, exc, model, Solver("dop853-numba", 1e-8, 1e-8), 0.04)
    psd = psd_along_chain(sim.t, sim.v)
    assert np.all(np.isfinite(psd.psd)) and psd.psd.max() > 0
    assert pick_wsl_from_psd(psd, local_band_edges(chain)) == []
