"""The batched angle-tolerance Monte Carlo (studies.monte_carlo)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from granular_wsl.analysis import mc_stats
from granular_wsl.analysis.wsl_tracking import wsl_reference
from granular_wsl.integrate import Solver
from granular_wsl.physics.chain import ChainFactory
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary
from granular_wsl.studies import monte_carlo as mc

SORT = ["half_width_deg", "seed", "method", "sample", "wsl"]


@pytest.fixture(scope="module")
def kw(config, material):
    # the batch's chains and seed, and the nonlinear runs (their ``every`` set per call: _runs)
    return dict(angles_deg=config["chains"]["paper"]["angles_deg"],
                factory=ChainFactory(material, config["precompression_N"], Boundary.from_config(config["boundary"])),
                seed=7, runs=mc.NonlinearRuns(0, 3.8e-9, Model("hertz", config["damping_tau_s"]),
                                              Solver("dop853-numba", 1e-8, 1e-8, 1e-6), 8.2e-4, 4e-3))


def _batch(kw, half_width_deg, indices, nonlinear_every, lanes=1):
    runs = replace(kw["runs"], every=nonlinear_every, lanes=lanes)
    return mc.mc_batch(kw["angles_deg"], kw["factory"], half_width_deg, kw["seed"], indices, runs)


def _study(kw, n, batch_size, nonlinear_every, half_width_deg=1.25):
    parts = [_batch(kw, half_width_deg, mc.batch_indices(n, batch_size, b), nonlinear_every)
             for b in range(mc.n_batches(n, batch_size))]
    return pd.concat(parts, ignore_index=True).sort_values(SORT, kind="stable").reset_index(drop=True)


def test_batches_cover_the_samples_once():
    assert mc.n_batches(10, 4) == 3 and mc.n_batches(8, 4) == 2 and mc.n_batches(1, 100) == 1
    got = [i for b in range(3) for i in mc.batch_indices(10, 4, b)]
    assert got == list(range(10))
    assert list(mc.batch_indices(10, 4, 2)) == [8, 9]
    with pytest.raises(ValueError, match="out of range"):
        mc.batch_indices(10, 4, 3)
    with pytest.raises(ValueError, match="batch_size"):
        mc.n_batches(10, 0)


def _linear(kw, half_width_deg, n, seed):
    return mc.angle_tolerance_linear(kw["angles_deg"], kw["factory"], half_width_deg, seed, range(n))[0]


def test_zero_tolerance_reproduces_the_nominal_modes(kw, paper_chain):
    df = _linear(kw, 0.0, 2, 0)
    ref = wsl_reference(paper_chain)
    assert np.allclose(df["mac"], 1.0, atol=1e-12)
    np.testing.assert_allclose(df["freq_hz"].to_numpy()[:3], ref.freq_hz, rtol=1e-13)


def test_angle_errors_spread_wsl1_most(kw):
    # WSL1 sits on the 5 deg contact, where beta(alpha) is steepest: +-1.25 deg spreads it most
    df = _linear(kw, 1.25, 150, 1)
    std = df.groupby("wsl")["rel_shift"].std()
    assert std["WSL1"] > std["WSL2"] > std["WSL3"] > 0.002
    # and its shift follows the error of its key contact (contact 2): smaller angle, stiffer
    w1 = df[df["wsl"] == "WSL1"]
    assert np.corrcoef(w1["key_angle_error_deg"], w1["rel_shift"])[0, 1] < -0.8


def test_the_linear_rows_of_a_batch_are_the_linear_study(kw):
    lin = _linear(kw, 1.25, 4, kw["seed"])
    got = _batch(kw, 1.25, range(4), 0)
    pd.testing.assert_frame_equal(got, lin, check_exact=True)


def test_nonlinear_chains_are_picked_by_global_index():
    assert mc.nonlinear_indices(range(5, 15), 5) == [5, 10]
    assert mc.nonlinear_indices(range(5, 15), 0) == []
    assert mc.nonlinear_indices(range(3), 1) == [0, 1, 2]


def test_two_batch_sizes_give_the_same_merged_table(kw):
    """12 chains, every 5th nonlinear, cut in batches of 12 and of 5: equal tables, bit for bit
    (the nonlinear runs too: simulate_batch with lanes = 1 keeps each run's own steps)."""
    one = _study(kw, 12, 12, 5)
    three = _study(kw, 12, 5, 5)
    pd.testing.assert_frame_equal(one, three, check_exact=True)
    assert sorted(set(one.loc[one.method == "nonlinear", "sample"])) == [0, 5, 10]


def test_half_widths_share_the_standard_errors(kw):
    a = _study(kw, 6, 6, 0, 1.25)
    b = _study(kw, 6, 6, 0, 0.625)
    np.testing.assert_allclose(b.key_angle_error_deg, 0.5 * a.key_angle_error_deg, rtol=1e-15)
    assert np.all(np.abs(a.key_angle_error_deg) <= 1.25)


def test_zero_half_width_gives_the_nominal_modes(kw, paper_chain):
    t = _study(kw, 2, 1, 0, 0.0)
    ref = wsl_reference(paper_chain)
    for label, f in zip(t.wsl, t.freq_hz):
        assert f == pytest.approx(ref.freq_hz[ref.index(label)], rel=1e-13)
    assert np.allclose(t.mac, 1.0, atol=1e-12)


def test_weak_drive_nonlinear_frequency_is_the_linear_one(kw):
    t = _study(kw, 2, 2, 1)
    nl = t[t.method == "nonlinear"]
    assert len(nl) == 2 * 3 and set(nl.integrator) == {"simulate_batch(dop853-numba, lanes=1)"}
    # 3.8 nm drive: the ring-down peak is the linear mode well inside one 250 Hz bin
    assert np.all(np.abs(nl.nl_minus_linear_hz) < 1.0)
    lin = t[t.method == "linear"].set_index(["sample", "wsl"]).freq_hz
    np.testing.assert_array_equal(nl.set_index(["sample", "wsl"]).freq_linear_hz, lin.loc[nl.set_index(["sample", "wsl"]).index])


def test_summary_intervals_come_from_mc_stats(kw):
    t = _study(kw, 40, 40, 20)
    s = mc.summarise_monte_carlo(t).set_index(["method", "wsl"])
    x = t[(t.method == "linear") & (t.wsl == "WSL1")].freq_hz.to_numpy()
    row = s.loc[("linear", "WSL1")]
    assert row.n == 40 and row.freq_std_hz == pytest.approx(x.std(ddof=1), rel=1e-12)
    assert (row.freq_std_ci_lo_hz, row.freq_std_ci_hi_hz) == pytest.approx(mc_stats.std_ci_kurtosis(x), rel=1e-12)
    assert row.freq_std_ci_lo_hz < row.freq_std_hz < row.freq_std_ci_hi_hz
    assert row.freq_mean_ci_lo_hz < row.freq_mean_hz < row.freq_mean_ci_hi_hz
    assert row.n_for_1pct_sigma == mc_stats.n_for_std_precision(row.freq_excess_kurtosis)
    nl = s.loc[("nonlinear", "WSL1")]  # 2 nonlinear chains: a chi-square interval, no kurtosis
    assert nl.n == 2 and np.isfinite(nl.freq_std_chi2_hi_hz) and np.isnan(nl.n_for_1pct_sigma)


def test_lock_step_lanes_agree_with_independent_steps_within_the_tolerance(kw):
    one = _batch(kw, 1.25, range(3), 1, lanes=1)
    lock = _batch(kw, 1.25, range(3), 1, lanes=16)
    a, b = (t[t.method == "nonlinear"].freq_hz.to_numpy() for t in (one, lock))
    # rtol 1e-8 on both paths: ring-down peaks of ~2e4 Hz differ by ~2e-4 Hz (measured 1.9e-4),
    # far inside the ~0.01 Hz nonlinear shift they measure; not bit for bit
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-3)
    assert not np.array_equal(a, b)
    assert set(lock.integrator.dropna()) == {"simulate_batch(dop853-numba, lanes=16)"}
