"""Every uncertainty the analysis layer reports, against a case with a known answer.

* PSD peaks (``wsl.pick_wsl_from_psd``, ``errors.peak_frequencies_hz``, the ring-down peak of
  ``sweeps.ringdown_frequency``): a Hann-windowed sine at a known off-bin frequency. The
  parabola through log PSD at the top three bins has a bias that depends only on the window
  and on the offset d of the line from the bin (in bins); for the Hann window it follows from
  the window's transform |W(nu)| = |sinc(nu) / (1 - nu^2)| (large-N limit), computed here
  independently of the code under test: at most 0.016 bin (at d = 0.3). The pickers must
  return f_true + that bias, and the stated half-bin uncertainty must cover the error.
* The BO period from the energy centre (``bloch.bo_period_from_centre``): a sinusoidal centre
  of known period, and the stated uncertainty T^2 / (2 T_w) (half the Rayleigh resolution).
* The solver's share of a PSD peak's uncertainty (``errors.solver_error_hz``,
  ``wsl_table.assemble_wsl_table``): a known frequency shift is measured as such, and the table
  adds it to the half-bin.
* The Monte Carlo intervals of ``mc_stats`` used by the summaries: coverage of the mean's
  interval by simulation (the standard deviation's intervals are in test_mc_stats.py).
* The eigenfrequencies' bound (``physics.linear.eigenmodes``, the eigen rows of wsl_peaks.csv):
  a uniform chain's closed-form spectrum, and a second solver.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import scipy

from granular_wsl.analysis import bloch, errors, mc_stats
from granular_wsl.analysis.spectra import psd_along_chain
from granular_wsl.analysis.wsl import pick_wsl_from_psd
from granular_wsl.analysis.wsl_table import assemble_wsl_table, peaks_to_rows
from granular_wsl.studies.sweeps import ringdown_frequency

FS = 1.0e6  # the pipeline's 1 us sampling
N = 40_000  # a 40 ms record: 25 Hz bins, as the chirp scene
BIN = FS / N
K0 = 800  # the line near 20 kHz (bin 800), like WSL1


def hann_kernel(nu: np.ndarray) -> np.ndarray:
    """|W(nu)| / |W(0)| of the (periodic) Hann window, nu in bins, large-N limit."""
    nu = np.asarray(nu, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.sinc(nu) / (1.0 - nu**2)
    return np.abs(np.where(np.isclose(np.abs(nu), 1.0), 0.5, k))


def parabola_bias(kernel, d: float) -> float:
    """Error (bins) of the log-parabola vertex through the three bins nearest a line at offset
    d in (-0.5, 0.5) bins above bin 0, for a peak of shape ``kernel`` (any power of it)."""
    a, b, c = np.log(kernel(np.array([-1.0 - d, -d, 1.0 - d])))
    return float(0.5 * (a - c) / (a - 2 * b + c) - d)


OFFSETS = [-0.45, -0.3, -0.1, 0.05, 0.2, 0.3, 0.37, 0.49]
HANN_MAX_BIAS = max(abs(parabola_bias(hann_kernel, d)) for d in np.linspace(-0.499, 0.499, 999))


def test_the_hann_parabola_bias_is_below_a_fiftieth_of_a_bin():
    # the bound the tests below use, from the window alone: 0.0160 bin at d = +-0.30
    assert 0.015 < HANN_MAX_BIAS < 0.02
    assert parabola_bias(hann_kernel, 0.3) > 0 > parabola_bias(hann_kernel, -0.3)  # odd in d


def _chain_signal(f_hz: float, n: int = N, decay_s: float | None = None, phase: float = 0.7) -> np.ndarray:
    """(n, 5) velocities: one line at f_hz localised on particles 2-3 of a 5-particle chain."""
    t = np.arange(n) / FS
    line = np.sin(2 * np.pi * f_hz * t + phase)
    if decay_s is not None:
        line *= np.exp(-t / decay_s)
    return t, line[:, None] * np.array([0.05, 1.0, 0.8, 0.1, 0.02])


def _band(f_lo: float, f_hi: float) -> dict[str, np.ndarray]:
    """Band edges of a 5-particle chain whose optical band is [f_lo, f_hi] (two unit cells)."""
    return {"is_unit_cell": np.array([1.0, 0.0, 1.0]), "f_b_hz": np.array([f_lo, f_lo, f_lo]),
            "f_c_hz": np.array([f_hi, f_hi, f_hi])}


@pytest.mark.parametrize("d", OFFSETS)
def test_psd_peak_of_an_off_bin_sine_is_the_line_plus_the_window_bias(d):
    f_true = (K0 + d) * BIN
    t, v = _chain_signal(f_true)
    psd = psd_along_chain(t, v)
    assert psd.resolution_hz == pytest.approx(BIN, rel=1e-9)  # 1/T of the 40 ms record (dt: arange rounding)
    (peak,) = pick_wsl_from_psd(psd, _band(f_true - 10 * BIN, f_true + 10 * BIN))
    err = (peak.freq_hz - f_true) / BIN
    # the refined estimate is the line plus the Hann bias of its offset, to 1e-6 bin: what is
    # left is the leakage of the image line at -f (2 f T = 1600 bins away, side lobes 1/(pi nu^3)
    # ~ 1e-10) and the O(1/N^2) difference between the N-point window and its large-N transform
    assert err == pytest.approx(parabola_bias(hann_kernel, d), abs=1e-6)
    assert abs(err) <= HANN_MAX_BIAS <= 0.1  # the refined estimate: within 0.1 bin, as claimed
    # the stated uncertainty is half a bin (the bound of the unrefined nearest-bin estimate,
    # which the refinement only improves) and covers the error
    assert peak.freq_uncertainty_hz == pytest.approx(0.5 * psd.resolution_hz, rel=1e-12)
    assert abs(peak.freq_hz - f_true) <= peak.freq_uncertainty_hz
    assert peak.peak_particles == (2, 3)


def test_psd_peak_of_a_ringing_line_has_the_bias_of_its_own_envelope():
    # the chirp's WSL lines ring down (tau = 12.5 ms) inside the record: the peak's shape is then
    # the transform of window x envelope, whose log-parabola bias is computed here from the
    # window alone (64x zero-padded FFT of w(t) exp(-t / tau), sampled at exact bin offsets)
    tau, d = 12.5e-3, 19 / 64
    f_true = (K0 + d) * BIN
    t, v = _chain_signal(f_true, decay_s=tau)
    w = scipy.signal.get_window("hann", N) * np.exp(-t / tau)
    pad = 64
    spec = np.abs(np.fft.fft(w, pad * N))

    def kernel(nu):
        return spec[np.rint(np.asarray(nu) * pad).astype(int) % (pad * N)]

    psd = psd_along_chain(t, v)
    (peak,) = pick_wsl_from_psd(psd, _band(f_true - 10 * BIN, f_true + 10 * BIN))
    err = (peak.freq_hz - f_true) / BIN
    bias = parabola_bias(kernel, d)
    assert abs(bias) < HANN_MAX_BIAS  # the decay widens the peak: the parabola fits it better
    assert err == pytest.approx(bias, abs=1e-6)  # as for the sine: leakage and 1/N^2 terms


def test_peak_frequencies_of_the_work_precision_report_are_refined_the_same_way():
    # errors.peak_frequencies_hz feeds wsl_freq_error_hz (the solver's share): same parabola
    for d in (-0.3, 0.2, 0.37):
        f_true = (K0 + d) * BIN
        t, v = _chain_signal(f_true)
        (f,) = errors.peak_frequencies_hz(t, v, n_peaks=1)
        assert (f - f_true) / BIN == pytest.approx(parabola_bias(hann_kernel, d), abs=1e-6)


@pytest.mark.parametrize("d0,shift_hz", [(0.31, 0.2), (0.46, 2.0)])
def test_peak_frequency_error_measures_a_known_shift(d0, shift_hz):
    # two records whose line differs by a known shift (inside one bin, and across a bin edge:
    # 0.46 -> 0.54 bin, the nearest bin changes): the reported solver error is that shift plus
    # the change of the parabola bias between the two offsets, computed from the window
    f_ref = (K0 + d0) * BIN
    t, v_ref = _chain_signal(f_ref)
    _, v = _chain_signal(f_ref + shift_hz)

    def offset(f):  # offset of f from its nearest bin, in bins
        return (f / BIN + 0.5) % 1.0 - 0.5

    got = errors.peak_frequency_error_hz(t, v, v_ref, n_peaks=1)
    want = shift_hz + BIN * (parabola_bias(hann_kernel, offset(f_ref + shift_hz)) - parabola_bias(hann_kernel, d0))
    assert got == pytest.approx(want, abs=1e-5)
    assert got == pytest.approx(shift_hz, abs=2 * HANN_MAX_BIAS * BIN)


@pytest.mark.parametrize("d", [-0.3, 0.25])
def test_ringdown_peak_of_a_padded_periodogram_is_the_line(d):
    # sweeps.ringdown_frequency: Hann, zero-padded 8x, parabola on the padded grid. The
    # padded grid samples the same kernel at 1/8 bin, where the parabola's bias is the Hann
    # bias of an 8x narrower offset, scaled back: below 3e-4 of a record bin (computed)
    n, pad = 4000, 8  # a 4 ms ring-down at 1 MHz: 250 Hz bins
    rec_bin = FS / n
    f_true = (80 + d) * rec_bin
    t, v = _chain_signal(f_true, n=n)

    def padded_kernel(nu):  # the same window's transform on the padded grid, nu in padded bins
        return hann_kernel(np.asarray(nu) / pad)

    d_pad = ((f_true / (rec_bin / pad)) + 0.5) % 1.0 - 0.5  # offset from the nearest padded bin
    bias = parabola_bias(padded_kernel, d_pad) * rec_bin / pad
    assert abs(bias) < 3e-4 * rec_bin
    got, frac, _ = ringdown_frequency(t, v, 0.0, f_true * 1.01, (2, 3))
    # the image at -f is 2 f T = 160 record bins away (side lobes ~1e-7): 1e-5 of a bin left
    assert got - f_true == pytest.approx(bias, abs=1e-5 * rec_bin)
    assert frac == pytest.approx((1.0 + 0.64) / (0.0025 + 1.0 + 0.64 + 0.01 + 0.0004), rel=1e-3)


# ------------------------------------------------------------------------- the BO period
BO_T = np.arange(0, 30e-3, 5e-6)


@pytest.mark.parametrize("f_bo,phase", [(437.0, 0.3), (437.0, 1.9), (611.3, 0.3), (1234.5, 1.9), (250.7, 0.3)])
def test_periodogram_period_of_a_known_centre_and_its_stated_uncertainty(f_bo, phase):
    x = 12 + 2 * np.cos(2 * np.pi * f_bo * BO_T + phase) * np.exp(-BO_T / 25e-3)
    r = bloch.bo_period_from_centre(BO_T, x, 2e-3)
    rayleigh = 1.0 / r.record_s
    # the peak of the 64x padded Hann periodogram, refined by a parabola on the padded grid
    # (bias < 1e-5 of a Rayleigh bin, the Hann bias at 1/64 bin), is pulled by the rest of the
    # record's spectrum through the side lobes (1/nu^3): the image at -f, 2 f T_w = 14-69 bins
    # away, and the removed linear trend; for >= 7 periods in the record that is < 1e-3 of the
    # Rayleigh bin (3e-6 to 3e-4 measured over these cases)
    assert abs(r.freq_hz - f_bo) < 1e-3 * rayleigh
    assert r.period_s == pytest.approx(1.0 / r.freq_hz, rel=1e-15)
    # the stated uncertainty: half the Rayleigh resolution 1/T_w, propagated to the period
    # (dT = df / f^2), T_w the analysed record (t >= 2 ms, samples x dt)
    assert r.record_s == pytest.approx(np.sum(BO_T >= 2e-3) * 5e-6, rel=1e-12)
    assert r.uncertainty_s == pytest.approx(r.period_s**2 * 0.5 * rayleigh, rel=1e-12)
    assert abs(r.period_s - 1.0 / f_bo) < r.uncertainty_s


def test_the_stated_bo_uncertainty_covers_a_line_the_record_cannot_resolve():
    # a second line 0.6 bins of a 28 ms record away (21 Hz), 0.4 x the amplitude, at any phase:
    # the two merge into one peak, which stays within the stated half-bin uncertainty of the
    # stronger line's period (measured up to 0.48 of it) for records of 1x and 2x 28 ms; a 4x
    # record (2.4 bins apart) resolves them, the neighbour's side lobe (Hann kernel ~0.03 at 2.4
    # bins, slope ~0.1 per bin) then moving the peak by < 0.01 bin
    f1, f2 = 437.0, 437.0 + 0.6 / 28e-3
    for length in (28e-3, 56e-3, 112e-3):
        for phase in np.linspace(0.0, 2 * np.pi, 6, endpoint=False):
            t = np.arange(0, 2e-3 + length, 5e-6)
            x = 12 + 2 * np.cos(2 * np.pi * f1 * t) + 0.8 * np.cos(2 * np.pi * f2 * t + phase)
            r = bloch.bo_period_from_centre(t, x, 2e-3)
            assert abs(r.period_s - 1 / f1) < r.uncertainty_s, (length, phase)
            if length > 100e-3:
                assert abs(r.freq_hz - f1) < 0.01 / r.record_s, phase


# ------------------------------------------------------------------ the solver's share
WP_ROWS = [
    {"method": "dop853-numba", "problem": "damped_long", "rtol": 1e-6, "wsl_freq_error_hz": 0.08},
    {"method": "dop853-numba", "problem": "damped_long", "rtol": 1e-8, "wsl_freq_error_hz": 2.5e-4},
    {"method": "dop853-numba", "problem": "damped", "rtol": 1e-8, "wsl_freq_error_hz": 6e-3},
]


def _psd_rows(scene: str, solver: str, rtol: float) -> pd.DataFrame:
    f_true = (K0 + 0.3) * BIN
    t, v = _chain_signal(f_true)
    peaks = pick_wsl_from_psd(psd_along_chain(t, v), _band(f_true - 10 * BIN, f_true + 10 * BIN))
    return peaks_to_rows(scene, "psd", peaks).assign(solver=solver, rtol=rtol)


def test_psd_uncertainty_is_the_half_bin_plus_the_solvers_error():
    rows = [_psd_rows("a", "granular_wsl.fast.dop853-numba", 1e-8), _psd_rows("b", "dop853-numba", 1e-7)]
    paper = pd.DataFrame({"source": ["numerical"], "label": ["WSL1"], "freq_hz": [20420.0]})
    t = assemble_wsl_table(rows, paper, {}, WP_ROWS).set_index("scene")
    assert np.allclose(t.resolution_uncertainty_hz, 0.5 * BIN, rtol=1e-12)
    # the run's rtol picks the tightest listed rtol at least as loose (conservative), and the
    # 40 ms problem where the report has it
    assert t.solver_error_hz["a"] == 2.5e-4 and t.solver_error_hz["b"] == 0.08
    np.testing.assert_allclose(t.freq_uncertainty_hz, t.resolution_uncertainty_hz + t.solver_error_hz, rtol=1e-15)
    assert t.freq_uncertainty_hz["b"] > t.freq_uncertainty_hz["a"] > 0.5 * BIN


def test_psd_uncertainty_is_unknown_where_the_solver_error_is():
    # no work-precision row for the method, or no report at all: the uncertainty is NaN, never
    # the half-bin alone (which would claim a solver error of zero)
    rows = [_psd_rows("a", "scipy.RK45", 1e-8)]
    paper = pd.DataFrame({"source": ["numerical"], "label": ["WSL1"], "freq_hz": [20420.0]})
    for wp in (WP_ROWS, None):
        t = assemble_wsl_table(rows, paper, {}, wp)
        assert np.isnan(t.solver_error_hz).all() and np.isnan(t.freq_uncertainty_hz).all()
        assert np.allclose(t.resolution_uncertainty_hz, 0.5 * BIN)


def test_solver_error_is_the_tightest_listed_tolerance_at_least_as_loose():
    assert errors.solver_error_hz(WP_ROWS, "dop853-numba", 1e-8) == 2.5e-4
    assert errors.solver_error_hz(WP_ROWS, "dop853-numba", 5e-8) == 0.08  # between rows: the looser
    assert errors.solver_error_hz(WP_ROWS, "dop853-numba", 1e-9) == 2.5e-4  # tighter than every row
    with pytest.raises(ValueError, match="rtol >= 1e-05"):
        errors.solver_error_hz(WP_ROWS, "dop853-numba", 1e-5)


# ------------------------------------------------------------ Monte Carlo intervals
@pytest.mark.parametrize("draw,n", [(lambda r, n: r.normal(0.0, 3.0, n), 10),
                                    (lambda r, n: r.uniform(-1.0, 1.0, n), 50)])
def test_mean_interval_covers_95_percent(draw, n):
    # 2000 samples: binomial sd of the coverage sqrt(0.95 x 0.05 / 2000) = 0.0049. The
    # Student-t interval is exact for normal data at any n; for the uniform (the angle-error
    # model, symmetric, light tails) its error is O(1/n), < 0.5 % at n = 50. So +- 0.015 (3 sd)
    rng = np.random.default_rng(11)
    hits = [lo <= 0.0 <= hi for lo, hi in (mc_stats.mean_ci(draw(rng, n)) for _ in range(2000))]
    assert np.mean(hits) == pytest.approx(0.95, abs=0.015)


def test_std_error_of_a_sample_std_matches_its_spread():
    # the standard error the tolerance tables give their Monte Carlo sigma (mc_sigma_se),
    # s sqrt((kappa - 1) / (4 n)), against the spread of s over 1000 replicates (uniform
    # errors, kappa = 1.8): the sd of s is known to sqrt(1 / (2 x 1000)) = 2.2 % (x3)
    from granular_wsl.studies.tolerance import _std_error_of_std

    x = np.random.default_rng(12).uniform(-1.0, 1.0, size=(1000, 400))
    stated = np.mean([_std_error_of_std(r) for r in x])
    assert stated == pytest.approx(np.std(x.std(axis=1, ddof=1), ddof=1), rel=0.07)


def test_std_error_of_a_sample_std_is_the_kurtosis_intervals_half_width():
    # the same asymptotics as mc_stats.std_ci_kurtosis: Var(ln s) = (2/(n-1) + g2/n) / 4, so
    # se / s = half the interval's log-width over z, to O(1/n) (G2 against kappa - 3: 2e-4 here)
    from granular_wsl.studies.tolerance import _std_error_of_std

    for draw in (lambda r: r.uniform(-1.0, 1.0, 5000), lambda r: r.laplace(0.0, 1.0, 5000)):
        y = draw(np.random.default_rng(13))
        lo, hi = mc_stats.std_ci_kurtosis(y)
        z = scipy.stats.norm.ppf(0.975)
        assert _std_error_of_std(y) / y.std(ddof=1) == pytest.approx(math.log(hi / lo) / (2 * z), rel=2e-3)


# ------------------------------------------------------------------ eigenfrequencies
def test_eigenfrequencies_of_a_uniform_chain_are_within_their_stated_bound(paper_chain):
    # a chain of N equal contacts with end springs of the same stiffness k: K = k tridiag(-1, 2, -1),
    # lambda_j = 4 k sin^2(j pi / (2 (N + 1))) exactly; the backward-stable tridiagonal solver
    # must land within its stated bound eps N ||K|| / (8 pi^2 m f) of that (the closed form's own
    # rounding is a few ulps of lambda, far inside)
    from dataclasses import replace

    from granular_wsl.physics.chain import build_chain
    from granular_wsl.physics.linear import eigenmodes
    from granular_wsl.physics.params import Boundary, Material

    mat = Material(density=2187.0, youngs_modulus=7.2e10, poisson_ratio=0.17, radius=9e-3, height=1.8e-2)
    base = build_chain("uniform", [90.0] * 30, mat, 100.0, Boundary(k_actuator=1e7, k_wall=1e7))
    k = float(base.k[0])
    chain = replace(base, k_actuator=k, k_wall=k)
    modes = eigenmodes(chain)
    n = chain.n_particles
    exact = np.sqrt(4 * k * np.sin(np.arange(1, n + 1) * np.pi / (2 * (n + 1))) ** 2 / chain.mass) / (2 * np.pi)
    assert np.all(np.abs(modes.freq_hz - exact) <= modes.freq_uncertainty_hz)
    assert np.all(modes.freq_uncertainty_hz > 0)


def test_eigenfrequency_bound_is_the_first_order_image_of_the_eigenvalue_bound(paper_chain):
    # the stated df is dlambda / (8 pi^2 m f) for dlambda = eps N max|lambda|: the change of
    # f = sqrt(lambda / m) / (2 pi) under that dlambda, to first order (its relative second-order
    # rest is dlambda / (4 lambda) < 1e-12 here)
    from granular_wsl.physics.linear import eigenmodes

    modes = eigenmodes(paper_chain)
    lam = (2 * np.pi * modes.freq_hz) ** 2 * paper_chain.mass
    dlam = np.finfo(float).eps * paper_chain.n_particles * lam.max()
    f_new = np.sqrt((lam + dlam) / paper_chain.mass) / (2 * np.pi)
    df = dlam / (4 * np.pi**2 * paper_chain.mass * (f_new + modes.freq_hz))  # f_new - f, without cancellation
    np.testing.assert_allclose(modes.freq_uncertainty_hz, df, rtol=1e-9)
    # and a second, independent solver (LAPACK's dense symmetric one) agrees within twice the bound
    K = np.diag(np.r_[paper_chain.k_actuator + paper_chain.k[0], paper_chain.k[:-1] + paper_chain.k[1:],
                      paper_chain.k[-1] + paper_chain.k_wall]) - np.diag(paper_chain.k, 1) - np.diag(paper_chain.k, -1)
    dense = np.sqrt(np.linalg.eigvalsh(K) / paper_chain.mass) / (2 * np.pi)
    assert np.all(np.abs(dense - modes.freq_hz) <= 2 * modes.freq_uncertainty_hz)
