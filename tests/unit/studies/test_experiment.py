"""Synthetic LDV (granular_wsl.experiment): projection, noise statistics, jitter, the on-disk
format, and the identity "zero noise => the experiment's WSL peaks are the simulation's"."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import WSLCriteria, WSLPeak, pick_wsl_from_psd
from granular_wsl.integrate import Solver, simulate
from granular_wsl.physics.chain import build_chain, local_band_edges
from granular_wsl.physics.excitation import Chirp, with_amplitude
from granular_wsl.physics.motion import Model, linear_wall_force_per_metre
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline import recordings as rec_io
from granular_wsl.studies import experiment as ex

FS_SIM = 1.0e6


def _grid(n: int = 20001, fs: float = FS_SIM) -> np.ndarray:
    return np.arange(n) / fs


def test_projection_is_cos_theta_and_reconstruction_inverts_it() -> None:
    t = _grid(2001)
    rng = np.random.default_rng(1)
    v = rng.normal(size=(t.size, 4))
    for angle in (0.0, 30.0, 45.0, 60.0):
        recs = ex.acquire_chain(t, v, ex.LDVSettings(beam_angle_deg=angle, sampling_rate_hz=FS_SIM,
                                                     noise_mode="none"))
        for r in recs:
            # same grid, no noise: the record is exactly the projected sample
            np.testing.assert_array_equal(r.v_beam_m_per_s, v[:, r.particle - 1] * math.cos(math.radians(angle)))
        _, back = ex.assemble(recs)
        np.testing.assert_allclose(back, v, rtol=1e-14, atol=0)
    # 45 deg: the beam sees 1/sqrt(2) of the axial velocity
    assert ex.beam_projection(np.array([1.0]), 45.0)[0] == pytest.approx(1 / math.sqrt(2), rel=1e-15)


def test_reconstruction_of_a_45_degree_recording_scales_by_sqrt2() -> None:
    # a real vibrometer file at 45 deg: the axial velocity is sqrt(2) x the beam reading, a number
    # typed here, not cos() of the module (a wrong reconstruction angle changes it)
    rec = ex.Recording(particle=3, t_s=_grid(11), v_beam_m_per_s=np.linspace(-1.0, 1.0, 11), beam_angle_deg=45.0,
                       sampling_rate_hz=FS_SIM, source="file")
    np.testing.assert_allclose(ex.axial_velocity(rec), np.sqrt(2.0) * rec.v_beam_m_per_s, rtol=1e-15)
    rec60 = ex.Recording(particle=3, t_s=_grid(11), v_beam_m_per_s=np.ones(11), beam_angle_deg=60.0,
                         sampling_rate_hz=FS_SIM, source="file")
    np.testing.assert_allclose(ex.axial_velocity(rec60), 2.0, rtol=1e-15)  # 1 / cos 60 deg


def test_noise_floor_statistics_independence_and_seeding() -> None:
    t = _grid(40001)
    v = np.zeros((t.size, 6))
    sigma = 2e-4
    s = ex.LDVSettings(noise_mode="floor", noise_floor_m_per_s=sigma, seed=7)
    recs = ex.acquire_chain(t, v, s)
    noise = np.column_stack([r.v_beam_m_per_s for r in recs])
    n = t.size
    # sample std of n Gaussian draws has relative standard error 1/sqrt(2n) = 0.35 %: allow 5 SE
    np.testing.assert_allclose(noise.std(axis=0), sigma, rtol=5 / math.sqrt(2 * n))
    assert np.all(np.abs(noise.mean(axis=0)) < 5 * sigma / math.sqrt(n))
    corr = np.corrcoef(noise.T)[np.triu_indices(6, 1)]
    assert np.all(np.abs(corr) < 5 / math.sqrt(n))  # independent acquisitions
    lag1 = [np.corrcoef(x[:-1], x[1:])[0, 1] for x in noise.T]
    assert np.all(np.abs(lag1) < 5 / math.sqrt(n))  # white
    # reproducible, and a particle's draw does not depend on which others are measured
    again = ex.acquire_chain(t, v, s, particles=[4])[0]
    np.testing.assert_array_equal(again.v_beam_m_per_s, recs[3].v_beam_m_per_s)
    other = ex.acquire_chain(t, v, ex.LDVSettings(noise_mode="floor", noise_floor_m_per_s=sigma, seed=8))
    assert not np.allclose(other[0].v_beam_m_per_s, recs[0].v_beam_m_per_s)
    # PSD floor of the reconstructed velocity: 2 (sigma / cos 45)^2 / fs
    tt, vv = ex.assemble(recs)
    p = psd_along_chain(tt, vv)
    level = ex.noise_psd_level(sigma, FS_SIM, 45.0)
    assert np.mean(p.psd[:, 10:-10]) == pytest.approx(level, rel=0.02)


def test_snr_sets_noise_power_relative_to_chain_signal_power() -> None:
    t = _grid(50001)
    amp = np.array([1.0, 0.3, 0.05])  # quiet particles get the same absolute floor
    v = np.sin(2 * np.pi * 15e3 * t)[:, None] * amp
    clean = ex.acquire_chain(t, v, ex.LDVSettings(noise_mode="none"))
    noisy = ex.acquire_chain(t, v, ex.LDVSettings(noise_mode="snr", snr_db=10.0, seed=3))
    sig = np.column_stack([r.v_beam_m_per_s for r in clean])
    err = np.column_stack([r.v_beam_m_per_s for r in noisy]) - sig
    p_sig = np.mean(sig**2)
    assert np.mean(err**2) / p_sig == pytest.approx(0.1, rel=0.02)
    np.testing.assert_allclose(err.std(axis=0), err.std(axis=0).mean(), rtol=0.03)


def test_trigger_jitter_shifts_each_record_by_its_drawn_delay() -> None:
    t = _grid(4001)
    f = 10e3
    v = np.tile(np.sin(2 * np.pi * f * t)[:, None], (1, 21))
    jit = 2e-6
    recs = ex.acquire_chain(t, v, ex.LDVSettings(noise_mode="none", trigger_jitter_s=jit,
                                                 record_length_s=3e-3, seed=11))
    delays = np.array([r.trigger_delay_s for r in recs])
    assert 0.5 * jit < delays.std() < 1.6 * jit  # 21 draws: chi-square bounds are ~0.7..1.3
    for r in recs:
        ref = np.sin(2 * np.pi * f * (r.t_s + r.trigger_delay_s)) * math.cos(math.pi / 4)
        keep = r.t_s + r.trigger_delay_s >= 0
        # cubic-spline interpolation of a 10 kHz sine sampled at 1 MHz: error ~ (2 pi f dt)^4/384
        np.testing.assert_allclose(r.v_beam_m_per_s[keep], ref[keep], atol=1e-6)


def test_record_longer_than_simulation_names_the_key() -> None:
    t = _grid(1001)
    with pytest.raises(ValueError, match="record_length_s"):
        ex.acquire_chain(t, np.zeros((t.size, 2)), ex.LDVSettings(record_length_s=2e-3))
    with pytest.raises(ValueError, match="beam_angle_deg"):
        ex.LDVSettings(beam_angle_deg=90.0)


def test_format_round_trip_and_missing_particle(tmp_path: Path) -> None:
    t = _grid(3001)
    v = np.random.default_rng(2).normal(scale=1e-3, size=(t.size, 3))
    recs = ex.acquire_chain(t, v, ex.LDVSettings(sampling_rate_hz=5e5, noise_mode="floor",
                                                 noise_floor_m_per_s=1e-5, trigger_jitter_s=1e-6))
    rec_io.write_recordings(tmp_path / "rec", recs, header={"scene": "unit"})
    back = rec_io.read_recordings(tmp_path / "rec")
    assert [r.particle for r in back] == [1, 2, 3]
    for a, b in zip(recs, back):
        np.testing.assert_allclose(b.v_beam_m_per_s, a.v_beam_m_per_s, rtol=1e-9, atol=0)
        np.testing.assert_allclose(b.t_s, a.t_s, rtol=0, atol=1e-15)
        assert b.beam_angle_deg == a.beam_angle_deg and b.sampling_rate_hz == a.sampling_rate_hz
        assert b.trigger_delay_s == pytest.approx(a.trigger_delay_s, rel=1e-11)
    with pytest.raises(ValueError, match="missing \\[2\\]"):
        ex.assemble([back[0], back[2]])
    with pytest.raises(ValueError, match="chain of 5 particles"):
        ex.assemble(back, n_particles=5)


def _hand_made_folder(root: Path) -> tuple[Path, float]:
    """Five particles, written by hand (not by write_recordings): a 12 kHz ring-down localised on
    particles 3 and 4, in mm/s along a 45 deg beam, 100 kHz sampling, plus a weak background."""
    fs, n, f0 = 100e3, 10000, 12e3
    root.mkdir()
    amps = {1: 0.02, 2: 0.2, 3: 1.0, 4: 0.8, 5: 0.05}
    lines = ["particle,file,beam_angle_deg,sampling_rate_hz,n_samples,velocity_units,trigger_delay_s,source"]
    for p, a in amps.items():
        name = f"p{p}.csv"
        lines.append(f"{p},{name},45,{fs},{n},mm/s,,real")
        rows = ["# a hand-made recording", "t_s,v_beam"]
        for k in range(n):
            tk = k / fs
            vb = a * math.exp(-tk / 0.03) * math.sin(2 * math.pi * f0 * tk) * math.cos(math.pi / 4)
            vb += 1e-3 * math.sin(2 * math.pi * 31e3 * tk + p)  # out-of-band background
            rows.append(f"{tk:.9e},{vb:.9e}")
        (root / name).write_text("\n".join(rows) + "\n")
    (root / "manifest.csv").write_text("\n".join(lines) + "\n")
    return root, f0


def test_hand_made_real_recordings_go_through_the_same_chain(tmp_path: Path) -> None:
    folder, f0 = _hand_made_folder(tmp_path / "real")
    recs = rec_io.read_recordings(folder)
    t, v = ex.assemble(recs)
    # units (mm/s) and projection undone: particle 3 peaks at 1 mm/s = 1e-3 m/s axial
    assert np.max(np.abs(v[:, 2])) == pytest.approx(1e-3, rel=0.02)
    psd = psd_along_chain(t, v, f_max_hz=40e3)
    edges = {"is_unit_cell": np.array([1.0]), "f_b_hz": np.array([10e3]), "f_c_hz": np.array([14e3])}
    peaks = pick_wsl_from_psd(psd, edges)
    assert [p.label for p in peaks] == ["WSL1"]
    assert peaks[0].freq_hz == pytest.approx(f0, abs=psd.resolution_hz)
    assert peaks[0].peak_particles == (3, 4)  # |amp| >= 0.5 max: particles 3 (1.0) and 4 (0.8)
    shape = ex.psd_mode_shape(psd, peaks[0].freq_hz)
    np.testing.assert_allclose(shape, [0.02, 0.2, 1.0, 0.8, 0.05], atol=0.01)
    sim = [WSLPeak("WSL1", 11.5e3, 10.0, (3, 4), 2.0, 3.4)]
    table = ex.comparison_table(sim, peaks)
    assert table.loc[0, "rel_error"] == pytest.approx((peaks[0].freq_hz - 11.5e3) / 11.5e3, rel=1e-12)
    assert table.loc[0, "exp_peak_particles"] == "3;4"


@pytest.fixture(scope="module")
def chirp_sim():
    """The paper chain under a 5-30 kHz chirp, 20 ms + 5 ms ring-down (~2 s with DOP853)."""
    mat = Material(2187.0, 7.2e10, 0.17, 9e-3, 18e-3)
    chain = build_chain("paper", [90, 5, 90, 7.5, 90, 15] + [90, 40] * 7, mat, 100.0, Boundary(4.2e7, 1.5e8))
    model = Model("hertz", 12.5e-3)
    exc = Chirp(1.0, 5e3, 30e3, 20e-3)
    exc = with_amplitude(exc, 0.55 / linear_wall_force_per_metre(chain, exc, model, 25e-3))
    sim = simulate(chain, exc, model, Solver("DOP853", 1e-8, 1e-8, 1e-6), 25e-3)
    return chain, sim


@pytest.mark.parametrize("fs, tol", [(1.0e6, 1e-9), (5.0e5, 0.05)])
def test_zero_noise_experiment_peaks_coincide_with_simulation(chirp_sim, fs: float, tol: float) -> None:
    """Same rate: the records are the simulation's samples times cos 45, so the peaks agree to
    rounding. Half the rate: 12501 instead of 25001 samples shift the bins by 4e-5 of their width,
    and the parabolic refinement lands within a few hundredths of a bin (tol, in bins)."""
    chain, sim = chirp_sim
    edges = local_band_edges(chain)
    p_sim = psd_along_chain(sim.t, sim.v, f_max_hz=40e3)
    sim_peaks = pick_wsl_from_psd(p_sim, edges)
    assert [p.label for p in sim_peaks] == ["WSL1", "WSL2", "WSL3"]
    t, v = ex.assemble(ex.acquire_chain(sim.t, sim.v, ex.LDVSettings(sampling_rate_hz=fs, noise_mode="none")))
    p_exp = psd_along_chain(t, v, f_max_hz=40e3)
    assert p_exp.resolution_hz == pytest.approx(p_sim.resolution_hz, rel=1e-4)
    exp_peaks = pick_wsl_from_psd(p_exp, edges)
    ok = ex.peaks_recovered(sim_peaks, exp_peaks, freq_tol_hz=tol * p_sim.resolution_hz)
    assert ok["success"], ok
    # mode shapes coincide too: to rounding at the same rate; at half the rate the bins move by
    # 4e-5 bin * n_bin ~ 0.02 bin at 20 kHz, which changes sqrt(PSD) at the peak by < 1 %
    for s in sim_peaks:
        np.testing.assert_allclose(ex.psd_mode_shape(p_exp, s.freq_hz), ex.psd_mode_shape(p_sim, s.freq_hz),
                                   atol=1e-9 if fs == FS_SIM else 1e-2)


def test_noise_sweep_equals_a_fresh_acquisition_per_draw(chirp_sim) -> None:
    # noise_sweep filters the record and builds each particle's spline once for all draws; a
    # draw's rows equal those of its own acquire_chain (filter and splines built anew), bit for bit,
    # with the anti-alias filter (half the rate) and the trigger jitter on
    chain, sim = chirp_sim
    edges = local_band_edges(chain)
    sim_peaks = pick_wsl_from_psd(psd_along_chain(sim.t, sim.v, f_max_hz=40e3), edges)
    base = ex.LDVSettings(sampling_rate_hz=5e5, trigger_jitter_s=2e-7, seed=4)
    psd = {"window": "hann", "nperseg": None, "t_start_s": 0.0, "f_max_hz": 40e3}
    got = ex.noise_sweep(sim.t, sim.v, base, ex.NoiseSweepSettings((20.0, -10.0), 2), sim_peaks, edges, WSLCriteria(),
                         psd)
    beams = np.concatenate([ex.beam_projection(sim.v[:, j], 45.0) for j in range(sim.v.shape[1])])
    for (_, row), (snr, k) in zip(got.iterrows(), [(20.0, 0), (20.0, 1), (-10.0, 0), (-10.0, 1)]):
        s = ex.LDVSettings(sampling_rate_hz=5e5, trigger_jitter_s=2e-7, seed=4 + k, noise_mode="snr", snr_db=snr)
        t, v = ex.assemble(ex.acquire_chain(sim.t, sim.v, s))
        p = psd_along_chain(t, v, **psd)
        ok = ex.peaks_recovered(sim_peaks, pick_wsl_from_psd(p, edges), p.resolution_hz)
        assert row["noise_rms_m_per_s"] == ex.noise_sigma(beams, s) and row["resolution_hz"] == p.resolution_hz
        assert all(row[key] == val or (isinstance(val, float) and math.isnan(val) and math.isnan(row[key]))
                   for key, val in ok.items())
    assert got["success"].iloc[0] and not got["success"].iloc[-1]  # 20 dB recovers the WSLs, -10 dB does not


@pytest.mark.slow
def test_real_recordings_folder_through_the_workflow(tmp_path: Path) -> None:
    """A hand-made recording set named in config `experiment.recordings` replaces the synthetic
    LDV with no code change: same rule, same PSD/WSL picking, comparison table marked 'real'."""
    import pandas as pd
    from wfcopy import result_files, snakemake, tiny_config, workflow_copy

    folder, f0 = _hand_made_folder(tmp_path / "lab_recordings")
    cfg = tiny_config()
    for sc in cfg["scenes"].values():  # only the tiny scene is measured (keeps the run to ~15 s)
        sc["products"] = [p for p in sc["products"] if p != "experiment"]
    cfg["scenes"]["tiny_chirp"]["products"].append("experiment")
    cfg["experiment"] = {"recordings": {"tiny_chirp": str(folder)}}
    cfg["figures"].update({"psd_scene": None, "spacetime": []})  # Figs. 3-4 draw measured scenes: none here
    wd = workflow_copy(tmp_path / "wf", cfg)
    res = snakemake(wd, "--cores", "1", "results/tables/experiment_vs_simulation.csv",
                    "results/experiment/wsl_tiny_chirp.csv")
    assert res.returncode == 0, res.stderr[-3000:]
    files = result_files(wd)
    assert not [f for f in files if f.startswith("results/experiment/recordings")], files  # no synthetic LDV ran
    exp = pd.read_csv(wd / "results/experiment/wsl_tiny_chirp.csv", comment="#")
    assert list(exp["label"]) == ["WSL1"] and exp.loc[0, "peak_particles"] == "3;4"
    assert exp.loc[0, "freq_hz"] == pytest.approx(f0, abs=10.0)  # 10 Hz = one bin of the 0.1 s record
    table = pd.read_csv(wd / "results/tables/experiment_vs_simulation.csv", comment="#")
    assert set(table["exp_source"]) == {"real"}
    assert {"label", "sim_freq_hz", "exp_freq_hz", "rel_error", "paper_sim_freq_hz"} <= set(table.columns)


def test_comparison_reproduces_the_papers_relative_errors(paper_wsl) -> None:
    """rel_error = (f_exp - f_sim)/f_sim is the paper's definition: applied to its own numbers
    (data_ref) it gives the 11.66 / 7.34 / 8.93 % it reports (to the printed 0.01 %)."""
    ref = ex.paper_reference(paper_wsl)
    sim = [WSLPeak(r.label, r.paper_sim_freq_hz, 10.0, (2, 3), 2.0, 2.5) for r in ref.itertuples()]
    exp = [WSLPeak(r.label, r.paper_exp_freq_hz, 10.0, (2, 3), 2.0, 2.5) for r in ref.itertuples()]
    table = ex.comparison_table(sim, exp, ref, max_rel_distance=0.15)
    reported = paper_wsl[paper_wsl["source"] == "experimental"].set_index("label")["rel_error_reported_pct"]
    for r in table.itertuples():
        assert 100 * r.rel_error == pytest.approx(reported[r.label], abs=0.005)
        assert r.paper_rel_error == pytest.approx(r.rel_error, rel=1e-12)
    # nearest frequency alone would pair sim WSL1 (20.42 kHz) with exp WSL2 (19.60 kHz);
    # the localisation decides: give the peaks the paper's particles and shuffle the labels
    parts = {"WSL1": (2, 3), "WSL2": (4, 5), "WSL3": (6, 7)}
    sim = [WSLPeak(p.label, p.freq_hz, 10.0, parts[p.label], 2.0, 2.5) for p in sim]
    exp = [WSLPeak(f"X{i}", p.freq_hz, 10.0, parts[p.label], 2.0, 2.5) for i, p in enumerate(exp[::-1])]
    pairs = ex.match_peaks(sim, exp, 0.15)
    assert [(s.label, e.freq_hz) for s, e in pairs] == [("WSL1", 22800), ("WSL2", 19600), ("WSL3", 17200)]
    # a lost peak leaves a gap, it does not shift the others
    pairs = ex.match_peaks(sim, [e for e in exp if e.freq_hz != 19600], 0.15)
    assert [e.freq_hz if e else None for _, e in pairs] == [22800, None, 17200]
    # and the frequency window still bounds the search
    assert all(e is None for _, e in ex.match_peaks(sim, exp, 0.05))


def test_analyse_recordings_is_the_simulations_own_chain(tmp_path: Path) -> None:
    """analyse_recordings = assemble -> psd_along_chain -> pick_wsl_from_psd -> spacetime_map,
    composed here by hand; a PSD window after the end of the record is refused with the key."""
    from granular_wsl.analysis.spacetime import spacetime_map

    folder, f0 = _hand_made_folder(tmp_path / "real")
    recs = rec_io.read_recordings(folder)
    mat = Material(2187.0, 7.2e10, 0.17, 9e-3, 18e-3)
    chain = build_chain("five", [90.0, 40.0, 90.0, 40.0], mat, 100.0, Boundary(4.2e7, 1.5e8))
    psd_cfg = {"window": "hann", "nperseg": None, "t_start_s": 0.0, "f_max_hz": 40e3}
    a = ex.analyse_recordings(recs, chain, psd_cfg, {}, block_s=1e-4)
    t, v = ex.assemble(recs, 5)
    np.testing.assert_array_equal(a.t, t)
    np.testing.assert_array_equal(a.v, v)
    psd = psd_along_chain(t, v, window="hann", nperseg=None, t_start_s=0.0, f_max_hz=40e3)
    np.testing.assert_array_equal(a.psd.psd, psd.psd)
    assert a.peaks == pick_wsl_from_psd(psd, local_band_edges(chain))
    st = spacetime_map(t, v, 10)  # 1e-4 s at 100 kHz
    np.testing.assert_array_equal(a.spacetime["abs_v"], st["abs_v"])
    assert np.isnan(a.trigger_delay_s).all() and a.trigger_delay_s.size == 5
    with pytest.raises(ValueError, match=r"psd.t_start_s = 0.2 s is not before the end .*Fix: lower"):
        ex.analyse_recordings(recs, chain, {**psd_cfg, "t_start_s": 0.2}, {}, block_s=1e-4)
