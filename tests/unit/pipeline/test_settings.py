"""The studies' settings objects built from the shipped config (``<Study>Settings.from_config``) hold the config's numbers: the
values each rule's script passed to its study before the settings objects existed."""
from __future__ import annotations

import dataclasses

from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.studies.claims import ClaimsSettings
from granular_wsl.studies.design import BlochSettings
from granular_wsl.studies.experiment import NoiseSweepSettings
from granular_wsl.studies.robust_design import RobustDesignSettings
from granular_wsl.studies.stability import StabilitySettings
from granular_wsl.studies.work_precision import WorkPrecisionSettings


def test_work_precision_settings_hold_the_config_numbers(config):
    wp = config["numerics"]["work_precision"]
    st = WorkPrecisionSettings.from_config(wp)
    assert st.duration_s == float(wp["duration_s"]) and isinstance(st.duration_s, float)
    assert st.scipy_rtols == dict(wp["scipy_rtols"]) and st.symplectic_dts == dict(wp["symplectic_dt_s"])
    assert list(st.fast_rtols) == list(wp["fast_rtols"]) and list(st.stiff_rtols) == list(wp["stiff_rtols"])
    assert (st.reference_rtol, st.repeats, st.target_error, st.long_duration_s) == (
        wp["reference_rtol"], wp["repeats"], wp["target_error"], wp["long_duration_s"])
    assert st.dt_sample_s == 1e-6  # not a config key: the study's default


def test_stability_settings_hold_the_config_numbers(config):
    cfg = config["numerics"]["stability"]
    st = StabilitySettings.from_config(cfg)
    assert {k: getattr(st, k) for k in cfg if k != "scene"} == {k: float(v) for k, v in cfg.items() if k != "scene"}
    assert len(cfg) - 1 == len(dataclasses.fields(st))  # every field comes from the config


def test_robust_design_settings_hold_the_config_numbers(config):
    rd = config["sensitivity"]["robust_design"]
    st = RobustDesignSettings.from_config(rd)
    assert list(st.resolutions_deg) == list(rd["resolutions_deg"])
    assert (st.samples, st.seed, st.bootstrap, st.refine) == (rd["samples"], rd["seed"], rd["bootstrap"], rd.get("refine"))
    assert (st.screen.top_k, st.screen.samples, st.screen.seed) == (rd["screen_top_k"], rd["screen_samples"],
                                                                    rd["screen_seed"])


def test_bloch_settings_hold_the_config_numbers(config):
    # the rule bloch passes scenes.<scene>.bloch as the config holds it (schema defaults filled)
    blocks = [sc["bloch"] for sc in config["scenes"].values() if "bloch" in sc]
    assert blocks
    for b in blocks:
        st = BlochSettings.from_config(b)
        assert (st.fraction, st.f_min_hz, st.f_max_hz) == (float(b["fraction"]), float(b["f_min_hz"]), float(b["f_max_hz"]))
        assert st.other_fractions == tuple(float(x) for x in b["other_fractions"])


def test_noise_sweep_settings_hold_the_config_numbers(config):
    sw = config["experiment"]["noise_sweep"]
    st = NoiseSweepSettings.from_config(sw)
    assert list(st.snr_db) == list(sw["snr_db"]) and st.seeds == int(sw["seeds"])
    assert st.freq_tol_bins == float(sw["freq_tol_bins"]) and st.max_rel_distance == 0.15  # the study's default


def test_claims_settings_hold_the_config_numbers(config):
    cl = config["claims"]
    st = ClaimsSettings.from_config(cl, config["damping_tau_s"], {})
    assert st.damping_tau_s == float(config["damping_tau_s"])
    assert (st.consistent_rel_tol, st.gravity_m_per_s2, st.q_frequency_hz) == (
        float(cl["consistent_rel_tol"]), float(cl["gravity_m_per_s2"]), float(cl["q_frequency_hz"]))
    assert st.criteria == WSLCriteria()
