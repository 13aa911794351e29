"""Nonlinear simulation (Eq. 4) -> PSD -> WSL peaks, against the eigenmodes and the paper."""
import numpy as np
import pytest
from helpers.drive import zero_crossing_frequency

from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import pick_wsl_from_modes, pick_wsl_from_psd
from granular_wsl.analysis.wsl_table import parse_particles
from granular_wsl.integrate import Solver, simulate
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.physics.excitation import Chirp, GaussianPulse, actuator_displacement
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.motion import Model, hertz_dynamic_force, make_rhs


@pytest.fixture(scope="module")
def chirp_run(paper_chain, config):
    sc = config["scenes"]["chirp"]["excitation"]
    exc = Chirp(amplitude_m=3.8e-9, f_start_hz=sc["f_start_hz"], f_end_hz=sc["f_end_hz"], sweep_s=sc["sweep_s"])
    sim = simulate(paper_chain, exc, Model(damping_tau_s=config["damping_tau_s"]),
                   Solver(method=config["solver"]["method"], rtol=1e-8, atol=1e-8),
                   config["scenes"]["chirp"]["duration_s"])
    return sim, psd_along_chain(sim.t, sim.v)


def test_psd_peaks_equal_eigenfrequencies_within_resolution(paper_chain, chirp_run):
    sim, psd = chirp_run
    be = local_band_edges(paper_chain)
    from_psd = {p.label: p for p in pick_wsl_from_psd(psd, be)}
    from_eig = {p.label: p for p in pick_wsl_from_modes(eigenmodes(paper_chain), be)}
    assert {"WSL1", "WSL2", "WSL3"} <= set(from_psd)
    for label in ("WSL1", "WSL2", "WSL3"):
        # an independent check: a spectral peak of the time-domain solution vs the eigenvalue.
        # The refined peak of an isolated ringing line is off by < 0.016 bin (the log-parabola
        # bias of the Hann window, test_uncertainty_analysis.py); the damping moves the line by
        # 1/(32 pi^2 tau^2 f) ~ 1e-3 Hz and the Hertz nonlinearity at 0.55 N by ~1e-6 relative
        # (the amplitude sweep); what remains is the chirp's forced response under the line
        # (measured 0.01-0.05 bin): 0.1 bin bounds the sum, 1/5 of the stated half-bin
        assert abs(from_psd[label].freq_hz - from_eig[label].freq_hz) <= 0.1 * psd.resolution_hz
        assert abs(from_psd[label].freq_hz - from_eig[label].freq_hz) <= from_psd[label].freq_uncertainty_hz
        assert from_psd[label].peak_particles == from_eig[label].peak_particles


def test_psd_peaks_match_paper(paper_chain, chirp_run, paper_wsl):
    _, psd = chirp_run
    got = {p.label: p for p in pick_wsl_from_psd(psd, local_band_edges(paper_chain))}
    for _, row in paper_wsl[paper_wsl.source == "numerical"].iterrows():
        # the paper's four-digit values (+-0.025 %) sit 0.10-0.17 % above our eigenfrequencies
        # (test_headline_pins: its chirp length and FFT resolution are not given), and the PSD
        # peaks equal the eigenfrequencies to 0.1 bin (1e-4 relative): so -0.18 % to -0.09 %,
        # where a 1 % stiffness error (0.5 % in frequency) fails
        dev = got[row.label].freq_hz / row.freq_hz - 1
        assert -1.8e-3 < dev < -0.9e-3, (row.label, dev)
        if isinstance(row.peak_particles, str):
            assert got[row.label].peak_particles == parse_particles(row.peak_particles)


def test_calibration_recovers_the_nominal_chain_from_simulated_psd_peaks(paper_chain, chirp_run, config, material):
    # the calibration's forward model is the linearised chain; its "measurement" here is the
    # nonlinear time-domain simulation's PSD peaks (another model: Eq. 4, a chirp, a PSD):
    # fitting the stiffening must return s = 1 within the peaks' resolution (uniform error,
    # sigma = resolution / sqrt(12))
    from granular_wsl.physics.params import Boundary
    from granular_wsl.studies import calibration as cal

    _, psd = chirp_run
    model = cal.ChainModel(tuple(config["chains"]["paper"]["angles_deg"]), material,
                           config["precompression_N"], Boundary.from_config(config["boundary"]))
    ref = cal.reference_for(model)
    got = {p.label: p.freq_hz for p in pick_wsl_from_psd(psd, local_band_edges(paper_chain))}
    y = np.array([got[label] for label in ref.labels])
    r = cal.fit(model, y, np.full(y.size, psd.resolution_hz / np.sqrt(12)), ["stiffening"], ref)
    assert abs(r.values[0] - 1.0) < max(3 * r.std[0], 1e-4)
    assert r.std[0] < 2e-3


def test_psd_resolution_is_one_over_record(chirp_run):
    sim, psd = chirp_run
    assert psd.resolution_hz == pytest.approx(1 / (sim.t.size * (sim.t[1] - sim.t[0])), rel=1e-9)  # dt from np.arange rounding


def test_static_state_is_an_equilibrium(paper_chain):
    # with u0 = 0 the dynamic forces vanish identically: the chain stays at rest
    rhs = make_rhs(paper_chain, GaussianPulse(amplitude_m=0.0, f_center_hz=1e4), Model())
    assert np.all(rhs(0.0, np.zeros(2 * paper_chain.n_particles)) == 0.0)


def test_hertz_force_is_exact_at_clamp_and_keeps_nan():
    x = np.array([-2.0, -1.0, -0.5, 0.0, 1e-12, 0.3, np.nan])
    g = hertz_dynamic_force(x)
    assert g[0] == -1.0 and g[1] == -1.0  # open contact: total force zero
    assert g[2] == pytest.approx(0.5**1.5 - 1, rel=1e-15)
    assert g[3] == 0.0
    assert g[4] == pytest.approx(1.5e-12, rel=1e-9)  # no cancellation against F0
    assert np.isnan(g[6])  # a NaN is never an open contact


def test_linear_model_matches_hertz_at_small_amplitude(paper_chain):
    exc = GaussianPulse(amplitude_m=1e-10, f_center_hz=18.24e3)
    s = Solver(rtol=1e-9, atol=1e-9)
    a = simulate(paper_chain, exc, Model(contact="hertz"), s, 4e-3)
    b = simulate(paper_chain, exc, Model(contact="linear"), s, 4e-3)
    # the Hertz nonlinearity enters at relative order |du|/delta ~ 1e-3 here
    assert np.max(np.abs(a.v - b.v)) / np.max(np.abs(b.v)) < 5e-3


def test_gaussian_pulse_envelope_is_half_at_t0_plus_minus_half_fwhm():
    # through the package's own u0(t): with f_c FWHM / 2 = 1/4 + 7 the carrier is +-1 at
    # t0 +- FWHM/2, so u0 there is the amplitude envelope itself: A/2 for an amplitude FWHM
    # (A/sqrt(2) would mean an intensity FWHM; A exp(-1/8) a sigma-width convention)
    fwhm, t0, amp = 0.82e-3, 2.0e-3, 3.0e-9
    p = GaussianPulse(amplitude_m=amp, f_center_hz=14.5 / fwhm, fwhm_s=fwhm, delay_s=t0)
    u = actuator_displacement(p, np.array([t0 - fwhm / 2, t0 + fwhm / 2, t0 - fwhm, t0 + fwhm]))
    assert u[0] == pytest.approx(-amp / 2, rel=1e-12) and u[1] == pytest.approx(amp / 2, rel=1e-12)
    assert abs(u[2]) < 1e-12 * amp and abs(u[3]) < 1e-12 * amp  # carrier zero at t0 +- FWHM
    # the envelope maximum is at t0: the first carrier crest after t0 is the largest sample
    t = t0 + (np.arange(-20, 21) + 0.25) / p.f_center_hz
    crest = actuator_displacement(p, t)
    assert np.argmax(crest) == 20 and 0.999 * amp < crest[20] < amp


def test_chirp_sweeps_5_to_30_khz_linearly_over_the_sweep(config):
    sc = config["scenes"]["chirp"]["excitation"]
    c = Chirp(amplitude_m=1.0, f_start_hz=sc["f_start_hz"], f_end_hz=sc["f_end_hz"], sweep_s=sc["sweep_s"],
              taper_s=0.0)
    t = np.linspace(0.0, c.sweep_s, 4_000_001)
    tm, f = zero_crossing_frequency(actuator_displacement(c, t), t)
    slope, f_start = np.polyfit(tm, f, 1)  # the measured line, extrapolated to both ends
    assert f_start == pytest.approx(5e3, rel=1e-5) and f_start + slope * c.sweep_s == pytest.approx(30e3, rel=1e-5)
    np.testing.assert_allclose(f, 5e3 + 25e3 * tm / c.sweep_s, rtol=1e-4)
    # 2 (f_start + f_end) / 2 T zero crossings: the phase is 2 pi (f_start t + (f_end - f_start) t^2 / 2T)
    assert tm.size + 1 == pytest.approx((5e3 + 30e3) * c.sweep_s, abs=2)
    tapered = Chirp(amplitude_m=1.0, sweep_s=1e-2, taper_s=1e-3)
    u = actuator_displacement(tapered, np.array([0.0, 1e-2, 1e-2 + 1e-9, 2e-2]))
    assert np.all(u == 0.0)  # the taper closes both ends; nothing after the sweep


def test_nonfinite_amplitude_is_refused():
    with pytest.raises(ValueError, match="amplitude"):
        GaussianPulse(amplitude_m=float("nan"), f_center_hz=1e4)


def test_nonfinite_state_raises(paper_chain):
    # a chain whose overlap is NaN (an invalid stiffness) must fail loudly, not run as "open"
    nan_beta = paper_chain.beta * np.where(np.arange(paper_chain.beta.size) == 3, np.nan, 1.0)
    with pytest.raises(ValueError, match=r"contact 4 is .*nan"):
        paper_chain.with_(beta=nan_beta)
