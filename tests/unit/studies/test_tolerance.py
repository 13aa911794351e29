"""Angle tolerance study (granular_wsl.studies.tolerance): the allocation meets its target and
is the cheapest, first order equals the sampled chains where the response is linear, and the
Monte Carlo picks the BO pair exactly as bloch.bo_from_modes does."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from granular_wsl.analysis.bloch import bo_from_modes
from granular_wsl.analysis.sensitivity import sensitivity_table
from granular_wsl.analysis.wsl_tracking import track_wsl, wsl_reference
from granular_wsl.physics.chain import ChainFactory, build_chain
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary
from granular_wsl.studies.angle_errors import fold_angle, uniform_errors
from granular_wsl.studies.misset_chains import _DriveSpectrum
from granular_wsl.studies.tolerance import (
    FirstOrderComparison,
    Target,
    allocate,
    first_order_vs_mc,
    linear_range_deg,
    sample_quantities,
    tolerance_budget,
)

G = np.array([-911.3, 0.0, -41.9, 0.0, -0.16, 3.0])  # Hz/deg, a WSL1-like gradient


@pytest.mark.parametrize("allocation", ["equal", "sensitivity_weighted"])
def test_allocation_meets_the_target_and_respects_caps(allocation):
    cap = np.array([5.0, 5.0, 3.75, 5.0, 0.2, 5.0])
    t = allocate(G, 50.0, cap, allocation)
    assert np.sum(G**2 * t**2) / 3 == pytest.approx(50.0**2, rel=1e-10)
    assert np.all(t <= cap + 1e-15)
    free = t < cap
    if allocation == "sensitivity_weighted":  # t_j^3 g_j^2 the same for every uncapped contact
        c = t[free] ** 3 * G[free] ** 2
        assert np.allclose(c, c[0], rtol=1e-10)
    else:
        assert np.allclose(t[free], t[free][0], rtol=1e-12)


def test_weighted_allocation_is_the_least_effort():
    # sum 1/t_j is smallest for t ~ |g|^(-2/3) among allocations meeting the same target
    g = np.abs(G[G != 0])
    cap = np.full(g.size, 1e6)
    t = allocate(g, 50.0, cap, "sensitivity_weighted")
    rng = np.random.default_rng(0)
    for _ in range(200):
        u = t * np.exp(0.3 * rng.normal(size=g.size))
        u *= 50.0 / math.sqrt(np.sum(g**2 * u**2) / 3)  # back onto the constraint
        assert np.sum(1 / u) >= np.sum(1 / t) * (1 - 1e-12)
    assert np.sum(1 / t) < np.sum(1 / allocate(g, 50.0, cap, "equal"))


def test_caps_that_meet_the_target_are_returned():
    cap = np.full(G.size, 1e-3)
    assert np.array_equal(allocate(G, 50.0, cap), cap)


@pytest.fixture(scope="module")
def paper(config, material):
    bnd = Boundary.from_config(config["boundary"])
    ch = build_chain("paper", config["chains"]["paper"]["angles_deg"], material, config["precompression_N"], bnd)
    exc = GaussianPulse(1.0, 20387.6, 8.2e-4)
    return ch, bnd, exc, sensitivity_table(ch, material, bo_excitation=exc)


def test_first_order_equals_sampled_chains_for_small_errors(paper, material):
    # At sigma = 0.01 deg the response is linear: the first-order prediction on the very draws
    # sampled matches the rebuilt chains to < 1 % rms (the quadratic rest scales with sigma^2,
    # measured 0.3 % for WSL1), and the MC sigma lies within 4 standard errors of first order.
    ch, bnd, exc, table = paper
    qs = ["WSL1_freq_hz", "WSL2_freq_hz", "WSL3_freq_hz", "bo_period_s", "WSL1_centre_particle"]
    r = first_order_vs_mc(table, ch.angles_deg, ChainFactory(material, ch.precompression_N, bnd), qs,
                          FirstOrderComparison((0.01,), 150, 3), bo_excitation=exc)
    assert (r.nonlinear_rms / r.mc_sigma < 0.01).all(), r
    assert (np.abs(r.mc_sigma - r.first_order_sigma) < 4 * r.mc_sigma_se).all(), r
    assert (r.swap_fraction == 0).all() and (r.agree == 1).all()


def test_monte_carlo_bo_pair_is_bloch_bo_from_modes(paper, material):
    # The Monte Carlo (all chains at once) picks the same dominant pair and period as
    # bloch.bo_from_modes, including chains (sigma 0.5 deg) where the pair differs from the nominal one.
    ch, bnd, exc, _ = paper
    err = uniform_errors(math.sqrt(3) * 0.5, ch.angles_deg.size, np.random.SeedSequence(5), 12)
    smp = sample_quantities(ch.angles_deg, ChainFactory(material, ch.precompression_N, bnd), err, ["bo_period_s"],
                            bo_excitation=exc)
    for e, (_, row) in zip(err, smp.iterrows()):
        c = build_chain("s", fold_angle(ch.angles_deg + e), material, ch.precompression_N, bnd)
        m = eigenmodes(c)
        ref = bo_from_modes(c, exc, m)
        assert (m.freq_hz[ref.mode_low], m.freq_hz[ref.mode_high]) == (row["bo_low_freq_hz"], row["bo_high_freq_hz"])
        assert row["bo_period_s"] == pytest.approx(ref.period_s, rel=1e-12)
    assert smp["bo_pair_changed"].sum() > 0


def test_monte_carlo_equals_the_chain_by_chain_loop(paper, material):
    # every column of the stacked Monte Carlo has the bits of one build_chain + eigenmodes +
    # track_wsl + tabulated-spectrum pick per chain (the loop the study ran before)
    ch, bnd, exc, _ = paper
    qs = ["WSL1_freq_hz", "WSL3_centre_particle", "bo_period_s", "bo_low_centre_particle"]
    err = uniform_errors(math.sqrt(3) * 0.3, ch.angles_deg.size, np.random.SeedSequence(11), 25)
    smp = sample_quantities(ch.angles_deg, ChainFactory(material, ch.precompression_N, bnd), err, qs, bo_excitation=exc)
    ref = wsl_reference(ch)
    spec = _DriveSpectrum(exc, 1.5 * float(eigenmodes(ch).freq_hz.max()))
    n = np.arange(1, ch.n_particles + 1)
    for s, e in enumerate(err):
        c = build_chain(f"s{s}", fold_angle(ch.angles_deg + e), material, ch.precompression_N, bnd)
        m = eigenmodes(c)
        idx, mac = track_wsl(m, ref)
        for w in ("WSL1", "WSL3"):
            i = int(idx[ref.index(w)])
            assert smp.at[s, f"{w}_freq_hz"] == m.freq_hz[i] and smp.at[s, f"{w}_mac"] == mac[ref.index(w)]
            assert smp.at[s, f"{w}_centre_particle"] == float((n * m.shapes[:, i] ** 2).sum())
        amp = c.k_actuator * np.abs(m.shapes[0]) * spec(m.freq_hz) / c.mass
        A = np.abs(np.outer(amp, amp) * (m.shapes.T @ (n[:, None] * m.shapes)))
        np.fill_diagonal(A, 0.0)
        lo, hi = sorted(np.unravel_index(int(np.argmax(np.triu(A))), A.shape))
        assert smp.at[s, "bo_period_s"] == 1.0 / float(m.freq_hz[hi] - m.freq_hz[lo])
        assert smp.at[s, "bo_low_centre_particle"] == float((n * m.shapes[:, lo] ** 2).sum())


def test_budget_rows_and_first_order_sigma(paper):
    ch, _, _, table = paper
    targets = [Target("WSL1_freq_hz", 0.01, True), Target("bo_period_s", 0.05, True)]
    b = tolerance_budget(table, ch.angles_deg, targets, 5.0)
    comb = b[b.quantity == "all"]
    assert len(comb) == ch.angles_deg.size
    comb_tol = comb.sort_values("contact").tolerance_deg.to_numpy()
    for t in targets:
        rows = b[b.quantity == t.quantity].sort_values("contact")
        row = rows.iloc[0]
        # the target's sigma is its half-width over the coverage factor (k = 2 by default)
        assert row.target_sigma == pytest.approx(t.half_width * abs(row.nominal) / 2.0, rel=1e-12)
        # its own tolerances give exactly that sigma (uniform errors: sigma = t / sqrt 3) ...
        g = rows.derivative.to_numpy()
        own = math.sqrt(np.sum(g**2 * rows.tolerance_deg.to_numpy() ** 2) / 3)
        assert own == pytest.approx(row.target_sigma, rel=1e-9)
        # ... and the combined ones (the smallest over the targets) at most that, as stated
        at = math.sqrt(np.sum(g**2 * comb_tol**2) / 3)
        assert row.sigma_at_tolerance == pytest.approx(at, rel=1e-12) and at <= row.target_sigma * (1 + 1e-9)
    share = b[b.quantity == "WSL1_freq_hz"].set_index("contact").variance_share
    assert share.idxmax() == 2 and share.sum() == pytest.approx(1.0)  # the 5 deg contact


def test_linear_range_stops_at_the_first_disagreement():
    cmp = pd.DataFrame({"quantity": ["a"] * 4 + ["b"] * 4, "sigma_deg": [0.1, 0.2, 0.3, 0.4] * 2,
                        "agree": [1, 1, 0, 1, 1, 1, 1, 1]})
    assert linear_range_deg(cmp, ["a", "b"]) == pytest.approx(math.sqrt(3) * 0.2)
    assert linear_range_deg(cmp, ["b"]) == pytest.approx(math.sqrt(3) * 0.4)
    with pytest.raises(ValueError, match="smaller sensitivity.monte_carlo.sigmas_deg"):
        linear_range_deg(cmp.assign(agree=0), ["a"])


def test_target_config_errors_name_the_key():
    assert Target.from_config("bo_period_s", {"relative": 0.05}, 2.0).absolute_half_width(2e-3) == pytest.approx(1e-4)
    with pytest.raises(ValueError, match="targets.WSL1_freq_hz"):
        Target.from_config("WSL1_freq_hz", {"relative": 0.01, "absolute": 5.0}, 2.0)
    with pytest.raises(ValueError, match="must be > 0"):
        Target.from_config("WSL1_freq_hz", {"absolute": -1.0}, 2.0)
