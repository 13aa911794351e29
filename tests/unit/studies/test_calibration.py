"""Calibration of the linearised chain to WSL frequencies (calibration.py)."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.physics.contact import hertz_beta
from granular_wsl.physics.chain import ChainFactory
from granular_wsl.physics.params import Boundary
from granular_wsl.studies import calibration as cal
from granular_wsl.studies import monte_carlo as mc
from granular_wsl.studies import sweeps


@pytest.fixture(scope="module")
def model(config, material):
    return cal.ChainModel(tuple(config["chains"]["paper"]["angles_deg"]), material,
                          config["precompression_N"], Boundary.from_config(config["boundary"]))


@pytest.fixture(scope="module")
def ref(model):
    return cal.reference_for(model)


def test_nominal_forward_chain_is_the_paper_chain(model, paper_chain):
    np.testing.assert_allclose(cal.forward_chain(model, {}).k, paper_chain.k, rtol=1e-12)


def test_forward_chain_has_the_bits_of_build_chain(model):
    # the remembered beta (one hertz_beta_array per material) against build_chain at each point a
    # fit visits: E changed, exponent, stiffening and end springs changed
    from dataclasses import replace

    from granular_wsl.physics.chain import build_chain
    from granular_wsl.physics.gravity import stiffness_equivalent_chain

    for p in ({}, {"youngs_modulus": 7.9e10, "exponent": 1.4}, {"stiffening": 1.2, "k_wall": 1.2e8}, {"exponent": 1.6}):
        q = {**model.nominal(), **p}
        mat = replace(model.material, youngs_modulus=q["youngs_modulus"])
        bnd = Boundary(q["k_actuator"], q["k_wall"])
        ch = build_chain("calibrated", model.angles_deg, mat, model.precompression_N, bnd)
        b90 = hertz_beta(90.0, mat)
        k = q["exponent"] * model.precompression_N / (model.precompression_N / b90) ** (2.0 / 3.0) \
            * (ch.beta / b90) ** (1.0 / q["exponent"]) * q["stiffening"]
        ref = stiffness_equivalent_chain(ch, k, name="calibrated")
        got = cal.forward_chain(model, p)
        for field in ("angles_deg", "beta", "k"):
            assert np.array_equal(getattr(got, field), getattr(ref, field)), (p, field)
        assert (got.mass, got.k_actuator, got.k_wall) == (ref.mass, ref.k_actuator, ref.k_wall)


def test_modulus_and_stiffening_are_degenerate(model, ref):
    # beta ~ E so k ~ E^(2/3): E x 1.2 is exactly a stiffening of 1.2^(2/3)
    a = cal.wsl_frequencies(model, {"youngs_modulus": 1.2 * model.material.youngs_modulus}, ref)
    b = cal.wsl_frequencies(model, {"stiffening": 1.2 ** (2 / 3)}, ref)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    with pytest.raises(ValueError, match="degenerate"):
        cal.fit(model, a, [50.0] * 3, ["youngs_modulus", "stiffening"], ref)


def test_frequencies_scale_as_cube_root_of_modulus_with_the_boundaries(model, ref):
    e = 1.3
    f0 = cal.wsl_frequencies(model, {}, ref, "all")
    f = cal.wsl_frequencies(model, {"youngs_modulus": e * model.material.youngs_modulus,
                                    "k_actuator": e ** (2 / 3) * model.boundary.k_actuator,
                                    "k_wall": e ** (2 / 3) * model.boundary.k_wall}, ref, "all")
    np.testing.assert_allclose(f / f0, e ** (1 / 3), rtol=1e-12)
    # with fixed boundary springs the WSLs move by slightly less than E^(1/3)
    s = cal.sensitivities(model, ref)["youngs_modulus"]
    assert np.all(s < 1 / 3) and np.all(s > 0.33)


def test_noise_free_synthetic_recovery_is_exact(model, ref):
    truth = {"stiffening": 1.09, "exponent": 1.42}
    y = cal.synthetic_measurement(model, truth, ref, 0.0, seed=0)
    r = cal.fit(model, y, [10.0] * 3, list(truth), ref)
    np.testing.assert_allclose(r.values, [truth[n] for n in r.names], rtol=1e-6)
    assert r.chi2 < 1e-8


def test_recovery_from_data_of_another_contact_model(model, ref, material):
    # not an inverse crime: the "measurement" comes from the exact (Johnson) eccentricity, the
    # fits use either model. The exact model recovers the truth; the paper's approximation,
    # which softens the hard contacts by up to 6 % (k_exact/k_approx = 0.942 at 5 deg), returns
    # a stiffening biased between the extreme ratios, and its chi^2 flags the misfit
    exact = cal.ChainModel(model.angles_deg, material, model.precompression_N, model.boundary, "exact")
    y = cal.wsl_frequencies(exact, {"stiffening": 1.09}, ref)
    good = cal.fit(exact, y, [10.0] * 3, ["stiffening"], ref)
    assert good.values[0] == pytest.approx(1.09, rel=1e-6) and good.chi2 < 1e-6
    biased = cal.fit(model, y, [10.0] * 3, ["stiffening"], ref)
    ratio = [(hertz_beta(a, material, "exact") / hertz_beta(a, material, "approx")) ** (2 / 3)
             for a in set(model.angles_deg)]
    assert 1.09 * min(ratio) < biased.values[0] < 1.09 * max(ratio)
    assert biased.values[0] < 1.09 - 3 * biased.std[0]  # a real bias, far outside its error bar
    assert biased.p_value < 1e-6


def test_noisy_synthetic_recovery_within_uncertainty(model, ref):
    nom = model.nominal()
    truth = {"youngs_modulus": 1.1 * nom["youngs_modulus"], "exponent": 1.4,
             "k_actuator": 1.3 * nom["k_actuator"], "k_wall": 0.8 * nom["k_wall"]}
    y = cal.synthetic_measurement(model, truth, ref, 20.0, seed=1, observable="all")
    r = cal.fit(model, y, np.full(y.size, 20.0), list(truth), ref, observable="all")
    z = (r.values - np.array([truth[n] for n in r.names])) / r.std
    assert np.all(np.abs(z) < 3), dict(zip(r.names, z))
    assert r.dof == y.size - 4 and 0.001 < r.p_value < 0.999


def test_one_uniform_cause_explains_the_paper_only_with_angle_errors(model, ref, paper_wsl, config, material):
    exp = paper_wsl[paper_wsl["source"] == "experimental"].set_index("label").loc[list(ref.labels), "freq_hz"]
    factory = ChainFactory(material, config["precompression_N"], Boundary.from_config(config["boundary"]))
    df, _, _ = mc.angle_tolerance_linear(config["chains"]["paper"]["angles_deg"], factory, 1.25, 0, range(200))
    sig_angle = df.groupby("wsl")["freq_hz"].std().loc[list(ref.labels)].to_numpy()
    cov = sweeps.wsl_covariance(df, 1.25, ref.labels)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), sig_angle, rtol=1e-12)
    tight = cal.fit(model, exp.to_numpy(), np.full(3, 25.0), ["stiffening"], ref)
    loose = cal.fit(model, exp.to_numpy(), np.hypot(sig_angle, 25.0), ["stiffening"], ref)
    corr = cal.fit(model, exp.to_numpy(), cov + 25.0**2 * np.eye(3), ["stiffening"], ref)
    assert tight.p_value < 1e-3  # 11.7 / 7.3 / 8.9 % are not one ratio at 25 Hz
    assert loose.p_value > 0.05  # but they are within the +-1.25 deg angle spread
    assert corr.p_value > 0.05  # also with the WSL1-WSL2 correlation of shared contacts
    assert 1.1 < loose.values[0] < 1.3
    # regression pins of our own output (chains 0-199 of seed 0, one SeedSequence([0, i]) per
    # chain as the pipeline's Monte Carlo draws them; its table uses 2 x 250 chains and quotes
    # s = 1.190 +- 0.017): a change here is a change of the result
    assert loose.values[0] == pytest.approx(1.18715, abs=5e-5) and loose.std[0] == pytest.approx(0.01621, abs=5e-5)
    assert corr.values[0] == pytest.approx(1.19207, abs=5e-5) and corr.std[0] == pytest.approx(0.01791, abs=5e-5)


def test_covariance_fit_equals_weighted_fit_when_diagonal(model, ref):
    y = cal.synthetic_measurement(model, {"stiffening": 1.1}, ref, 30.0, seed=4)
    sig = np.array([40.0, 30.0, 20.0])
    a = cal.fit(model, y, sig, ["stiffening"], ref)
    b = cal.fit(model, y, np.diag(sig**2), ["stiffening"], ref)
    assert a.values[0] == pytest.approx(b.values[0], rel=1e-9)
    assert a.chi2 == pytest.approx(b.chi2, rel=1e-6)
