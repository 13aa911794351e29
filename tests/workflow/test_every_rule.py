"""Every rule of the workflow runs under test, and its tables are checked for their columns,
finite values and verdicts (not only for existence).

The run is the session's shared ``pipeline_run`` (tests/shared_runs.py): in CI the
repository's own results of the shipped config.yaml (``.ci/run`` makes them before pytest),
elsewhere one snakemake invocation in a private copy with the studies shrunk (sweep samples,
noise levels, design grids, stability and work-precision durations; ``wfcopy.shrunk_config``)
so that it takes minutes. The checks hold for both: sizes are read from the run's config.
Marked ``slow``.
"""
from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
import yaml
from helpers.fig5_fits import FITTED
from wfcopy import ROOT, TARGETS, planned_jobs, shrunk_config, snakemake  # noqa: F401 (re-exported)

pytestmark = pytest.mark.slow

@pytest.fixture(scope="module")
def run(pipeline_run):
    return pipeline_run.wd


@pytest.fixture(scope="module")
def cfg(pipeline_run):
    return pipeline_run.config


def table(wd, name: str) -> pd.DataFrame:
    return pd.read_csv(wd / "results" / "tables" / name, comment="#")


def assert_finite(df: pd.DataFrame, allow_nan: tuple[str, ...] = ()) -> None:
    for c in df.select_dtypes("number").columns:
        if c not in allow_nan:
            assert np.all(np.isfinite(df[c])), c


def test_every_rule_ran(run):
    # each rule of the workflow ran: every rule writes a benchmark under results/benchmarks/rules/
    rules = set()
    for smk in (ROOT / "workflow" / "rules").glob("*.smk"):
        rules |= set(re.findall(r"^rule (\w+):", smk.read_text(), flags=re.M))
    ran = {p.name.split(".")[0] for p in (run / "results" / "benchmarks" / "rules").iterdir()}
    assert rules - {"all"} - ran == set(), sorted(rules - ran)


def test_the_chains_carry_the_fitted_designs(run):
    # each fitted design's parameters come out of the DAG: design_fit picks the least-mismatch
    # feasible row of the search table (the full search's winner, on this grid around it), the
    # chain built by design_chain carries it (graded parity, soft angle, f_b profile), and the
    # winner meets the paper's claim it was fitted to (data_ref/fig5_claims.csv)
    claims = pd.read_csv(ROOT / "data_ref" / "fig5_claims.csv", comment="#").set_index("design")
    for name in ("linear", "quadratic", "quadratic_soft90", "linear_inband"):
        fit = table(run, f"design_fit_{name}.csv")
        assert len(fit) == 1
        fit = fit.iloc[0]
        t = table(run, f"design_search_{fit.search_design}.csv")
        assert {"mismatch", "feasible", "loc_first_particle", "loc_last_particle", "bo_period_s",
                "bo_period_uncertainty_s", "bo_period_eigen_s", "in_band_last_particle"} <= set(t.columns)
        ok = t[t.feasible == 1]
        assert len(ok) >= 2 and np.all(np.isfinite(ok.mismatch)) and np.all(ok.bo_period_s > 0)
        assert_finite(ok, allow_nan=("in_band_first_particle", "in_band_last_particle"))
        assert (fit.n_grid, fit.n_feasible) == (len(t), len(ok))
        if name == "linear_inband":  # the constrained selection: linear's fit, wall end moved into band
            lin = table(run, "design_fit_linear.csv").iloc[0]
            ok = ok[(ok.in_band_last_particle == 20) & (ok.graded_contacts == lin.graded_contacts)
                    & (ok.soft_angle_deg == lin.soft_angle_deg) & (ok.f_b_start_hz == lin.f_b_start_hz)]
        best = ok.loc[ok.mismatch.idxmin()]
        assert fit.mismatch == best.mismatch and fit.fitted_to in claims.index
        for key, value in FITTED[name].items():
            assert fit[key] == best[key] == value, (name, key)
        chain = pd.read_csv(run / "results" / "chains" / f"{name}.csv", comment="#")
        assert (chain.fitted_to == fit.fitted_to).all() and chain.design_source[0].startswith("a fit to the paper's")
        graded = chain.graded.to_numpy() == 1
        assert np.flatnonzero(graded)[0] == (0 if fit.graded_contacts == "odd" else 1)  # contact 1 or 2
        assert np.all(chain.angle_deg[~graded] == fit.soft_angle_deg)
        f_b = chain.target_f_b_hz[graded].to_numpy()
        assert (f_b[0], f_b[-1]) == pytest.approx((fit.f_b_start_hz, fit.f_b_end_hz), rel=1e-12)
        c = claims.loc[fit.fitted_to]
        if name in ("linear", "quadratic"):  # the fit meets its claim: range exactly, period within its uncertainty
            assert (best.loc_first_particle, best.loc_last_particle) == (c.loc_first_particle, c.loc_last_particle)
            assert abs(best.bo_period_s - c.bo_period_s) < best.bo_period_uncertainty_s
    # the rounded variants are built from their parent's fit, rounded (not part of the fit)
    for child, parent in (("linear_r03", "linear"), ("quadratic_r25", "quadratic")):
        a, b = (pd.read_csv(run / "results" / "chains" / f"{n}.csv", comment="#") for n in (child, parent))
        np.testing.assert_array_equal(a.target_f_b_hz, b.target_f_b_hz)
        np.testing.assert_array_equal(a.angle_exact_deg, b.angle_exact_deg)
        assert not np.array_equal(a.angle_deg, b.angle_deg)
    bo = table(run, "bloch_oscillations.csv").set_index("scene")
    assert bo.fitted_to["bo_linear_r03"] == "linear" and "rounded to 0.3 deg" in bo.not_in_fit["bo_linear_r03"]
    assert "nonlinear Hertz" in bo.not_in_fit["bo_linear"] and bo.fit_design["bo_linear_inband"] == "linear_inband"
    assert "constrained selection" in bo.not_in_fit["bo_linear_inband"]
    assert (bo.fit_bo_period_s["bo_linear"], bo.fit_mismatch["bo_linear"]) == pytest.approx(
        (table(run, "design_fit_linear.csv").bo_period_s[0], table(run, "design_fit_linear.csv").mismatch[0]), rel=1e-11)


def test_claims_table_verdicts(run):
    t = table(run, "claims.csv")
    assert {"claim", "paper_value", "recomputed_value", "verdict", "units", "notes"} <= set(t.columns)
    assert t.verdict.notna().all() and (t.verdict.str.len() > 0).all()
    assert np.all(np.isfinite(t.recomputed_value))
    v = t.set_index("claim").verdict
    assert v["damping_tau_printed_quality_factor"].startswith("misprint")
    assert (v.str.startswith("confirmed")).sum() >= 3


def test_calibration_table_verdicts(run):
    t = table(run, "calibration.csv")
    syn = t[t.data == "synthetic"]
    assert len(syn) >= 4 and (syn.verdict == "recovered").all()
    assert np.all(np.abs(syn.z_truth) < 3)
    exp = t[(t.data == "experiment") & (t.sigma_model.str.startswith("angle cov"))].set_index("case")
    assert exp.loc["stiffening", "verdict"] == "consistent" and exp.loc["exponent", "verdict"] == "rejected"
    # the angle covariance from the Monte Carlo's 500 draws: s within 0.02 of the docs' 1.19
    assert exp.loc["stiffening", "fitted"] == pytest.approx(1.19, abs=0.02)
    floor = t[(t.data == "experiment") & t.sigma_model.str.contains("floor only")]
    assert (floor.verdict == "rejected").all()
    assert_finite(t[["chi2", "p_value", "fitted", "std", "nominal"]])
    r = table(run, "calibration_residuals.csv")
    assert_finite(r[["measured_hz", "model_hz", "residual_hz", "sigma_hz", "normalised_residual"]])


def test_model_error_of_the_linearised_chirp(run):
    t = table(run, "model_error.csv")
    assert len(t) >= 1
    assert_finite(t.select_dtypes("number"))
    row = t.iloc[0]
    # linearised contacts at 0.55 N: a visible velocity error, peaks within a few PSD bins
    assert 1e-4 < row.velocity_error_rel_max < 1.0
    assert row.peak_shift_max_hz <= 3 * row.psd_resolution_hz
    assert row.max_transmitted_force_full_N == pytest.approx(0.55, rel=0.05)


def test_stability_verdicts_all_pass(run):
    t = table(run, "stability.csv")
    assert len(t) >= 10 and {"case", "method", "error", "criterion", "passed"} <= set(t.columns)
    assert t.passed.astype(bool).all(), t[~t.passed.astype(bool)].to_string()
    ok = t[t.method != "refused"] if "refused" in set(t.method) else t
    assert np.all(np.isfinite(ok.error.dropna())) and ok.error.notna().sum() >= 9
    routes = t.set_index("case").method
    assert routes["tau_1e-8"] == "radau-numba" and routes["k_wall_1e12"] == "radau-numba"  # stiff: routed
    assert routes["paper"] == "dop853-numba"


def test_noise_sweep_success_falls_with_noise(run, cfg):
    s = table(run, "noise_sweep_summary.csv").set_index("snr_db")
    levels = sorted(float(x) for x in cfg["experiment"]["noise_sweep"]["snr_db"])
    assert sorted(s.index) == levels and {20.0, -20.0} <= set(levels)
    assert_finite(s[["n_seeds", "success_rate", "n_exp_mean", "noise_rms_m_per_s"]])
    # at 20 dB every draw finds the three WSLs within 1 Hz (0.04 bin) of the simulation; at -20 dB none
    assert s.success_rate[20.0] == 1.0 and s.n_matched_mean[20.0] == 3 and s.max_freq_error_hz[20.0] < 1.0
    assert s.success_rate[-20.0] == 0.0
    assert s.noise_rms_m_per_s[-20.0] == pytest.approx(100 * s.noise_rms_m_per_s[20.0], rel=1e-6)  # 40 dB apart
    t = table(run, "noise_sweep.csv")
    assert sorted(set(t.snr_db)) == levels


def test_sweep_tables(run, cfg):
    a = table(run, "angle_tolerance.csv")
    lin = a[a.method == "linear"]
    assert set(lin.wsl) >= {"WSL1", "WSL2"}
    assert_finite(lin[["freq_hz", "mode_index", "mac", "pair_energy_fraction", "participation", "centre_particle",
                       "freq_nominal_hz", "rel_shift", "key_angle_error_deg"]])
    mc = cfg["sweeps"]["angle_tolerance"]["default"]
    assert len(lin) == 3 * mc["n_samples"] * len(mc["half_widths_deg"])  # every chain, three WSLs
    assert np.all(np.abs(lin.key_angle_error_deg) <= max(mc["half_widths_deg"]))
    for w, g in lin.groupby("wsl"):  # +-1.25 deg moves the WSLs by per cents, never by half
        assert 0 < g.freq_hz.std() < 0.1 * g.freq_hz.mean(), w
    nl = a[a.method != "linear"]
    assert len(nl) >= 1
    assert_finite(nl[["freq_hz", "freq_linear_hz", "resolution_hz", "amplitude_m"]])
    assert np.all(np.abs(nl.freq_hz - nl.freq_linear_hz) <= nl.resolution_hz)  # weak drive: the linear mode
    summ = table(run, "angle_tolerance_summary.csv")
    assert_finite(summ[summ.method == "linear"].select_dtypes("number"))
    assert_finite(summ[["freq_nominal_hz", "freq_mean_hz", "mac_min"]])  # (std of one nonlinear draw: NaN)
    m = table(run, "amplitude_sweep.csv").sort_values("drive")
    assert sorted(m.drive) == sorted(float(d) for d in cfg["sweeps"]["amplitude"]["default"]["drives"])
    assert_finite(m.select_dtypes("number"))
    # the weakest drive rings at the linear WSL1; near opening the Hertz contact softens it
    assert abs(m.rel_shift_vs_linear.iloc[0]) < 1e-5 and m.rel_shift_vs_linear.iloc[-1] < -1e-3
    s = table(run, "amplitude_sweep_summary.csv")
    assert_finite(s.select_dtypes("number"), allow_nan=("opening_amplitude_interpolated_m",))


def test_bloch_table_and_figures(run):
    b = table(run, "bloch_oscillations.csv").set_index("scene")
    assert len(b) == 8
    assert_finite(b[["loc_first_particle", "loc_last_particle", "bo_period_s", "bo_period_uncertainty_s",
                     "bo_period_eigen_s", "centre_mean_particle", "max_transmitted_force_N", "min_relative_compression"]])
    # the README's Fig. 5 numbers from the full Hertz simulation (pins of our own output)
    assert (b.loc_first_particle["bo_linear"], b.loc_last_particle["bo_linear"]) == (10, 21)
    assert (b.loc_first_particle["bo_quadratic"], b.loc_last_particle["bo_quadratic"]) == (7, 15)
    assert b.bo_period_s["bo_linear"] == pytest.approx(2.436e-3, abs=5e-7)
    assert b.bo_period_uncertainty_s["bo_linear"] == pytest.approx(0.111e-3, abs=5e-7)
    assert b.bo_period_s["bo_quadratic"] == pytest.approx(1.561e-3, abs=5e-7)
    assert b.bo_period_uncertainty_s["bo_quadratic"] == pytest.approx(0.046e-3, abs=5e-7)
    assert np.all(b.min_relative_compression > 0.99)  # weak drive: contacts stay closed
    for fig in ("fig1e", "fig2", "fig3", "fig4", "fig5"):
        for ext in ("png", "pdf"):
            p = run / "results" / "figures" / f"{fig}.{ext}"
            assert p.stat().st_size > 10_000, p
    w = table(run, "wsl_peaks.csv")
    chirp = w[(w.scene == "chirp") & (w.source == "psd")].set_index("label")
    # the README's PSD peaks (pin of our own output, +- 0.5 Hz)
    for label, f in (("WSL1", 20386.3), ("WSL2", 18241.6), ("WSL3", 15768.1)):
        assert chirp.freq_hz[label] == pytest.approx(f, abs=0.5)
    assert "chirp_tau_printed" not in set(w[w.source == "psd"].scene)  # the printed tau: no WSL peak


def test_sensitivities_and_budget(run):
    # the contract columns; the paper chain's WSL1 hangs on contact 2 (the 5 deg contact), a 90 deg
    # contact has no first-order sensitivity (beta is stationary there), and every allowed
    # tolerance is positive and no larger than the configured cap
    s = table(run, "sensitivities_paper.csv")
    assert {"quantity", "parameter", "contact", "value", "derivative"} <= set(s.columns)
    w1 = s[(s.quantity == "WSL1_freq_hz") & (s.parameter == "angle_deg")].set_index("contact")
    assert int(w1.derivative.abs().idxmax()) == 2 and w1.loc[2, "derivative"] < 0
    assert abs(w1.loc[1, "derivative"]) < 1e-6 * abs(w1.loc[2, "derivative"])
    assert set(s.parameter) >= {"angle_deg", "precompression_N", "youngs_modulus", "poisson_ratio", "density",
                                "k_actuator_N_per_m", "k_wall_N_per_m"}
    assert_finite(s, allow_nan=("contact",))
    b = table(run, "tolerance_budget_pulse_wsl1.csv")
    assert (b.tolerance_deg > 0).all() and (b.tolerance_deg <= 5.0 + 1e-12).all()


def test_robust_design_table(run):
    t = table(run, "robust_design.csv")
    assert len(t) == 2 * 2 * 3  # families x resolutions x (fit exact, fit rounded, robust)
    assert set(t.role) == {"fit_exact", "fit_rounded", "robust"} and set(t.resolution_deg) == {0.3, 2.5}
    # the fit at exact angles is the search's least-mismatch design: it meets the claim itself
    assert (t[t.role == "fit_exact"].meets_claim_nominal == 1).all()
    rob = t[t.role == "robust"]
    assert_finite(rob[["objective", "objective_mc", "bo_period_std_s", "gain_std_ratio", "gain_std_ratio_se",
                       "gain_objective_ratio", "gain_claim_fraction", "frac_all_claim"]])
    assert np.all((t.frac_all_claim >= 0) & (t.frac_all_claim <= t.frac_period_within_5pct))
    o = table(run, "robust_design_objective.csv")
    assert {"family", "search_row", "resolution_deg", "objective", "meets_claim_nominal",
            "screen_objective_mc"} <= set(o.columns)
    assert (run / "results" / "figures" / "robust_design.png").stat().st_size > 0


def test_changing_one_angle_of_one_chain_reruns_only_that_chain(run, cfg, tmp_path):
    # the everyday loop: one contact angle of the dimer chain changed in the config; Snakemake
    # plans that chain's jobs and the figure that draws it, and nothing of the other chains
    # (a dry run: the overlay lives outside the run's directory, which may be the repository)
    angles = list(cfg["chains"]["dimer"]["angles_deg"])
    angles[1] = float(angles[1]) + 0.5
    overlay = tmp_path / "one_angle.yaml"
    overlay.write_text(yaml.safe_dump({"chains": {"dimer": {"angles_deg": angles}}}))
    # targets before --configfile, which takes every following word as a config file
    res = snakemake(run, "-n", "--cores", "2", *TARGETS, "--configfile", "config.yaml", str(overlay))
    assert res.returncode == 0, res.stderr[-3000:]
    planned = planned_jobs(res.stdout + res.stderr)
    assert ("chain", "chain=dimer") in planned, planned
    assert planned <= {("chain", "chain=dimer"), ("eigenmodes", "chain=dimer"), ("fig2", "")}, planned
    # and the unchanged config plans nothing
    res = snakemake(run, "-n", "--cores", "2", *TARGETS)
    assert res.returncode == 0 and planned_jobs(res.stdout + res.stderr) == set(), res.stdout[-2000:]


def test_editing_a_description_reruns_nothing(run, cfg, tmp_path):
    # descriptions are text for people (no output carries them): new descriptions for every design
    # (searched, fitted, rounded) plan no job, where they used to rerun the design searches
    overlay = tmp_path / "descriptions.yaml"
    overlay.write_text(yaml.safe_dump({"designs": {d: {"description": f"edited description of {d}"}
                                                   for d in cfg["designs"]}}))
    res = snakemake(run, "-n", "--cores", "2", *TARGETS, "--configfile", "config.yaml", str(overlay))
    assert res.returncode == 0, res.stderr[-3000:]
    assert planned_jobs(res.stdout + res.stderr) == set(), res.stdout[-2000:]
