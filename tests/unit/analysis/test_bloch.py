"""Bloch-oscillation analysis (granular_wsl.bloch): energy, localisation, BO period vs eigenmodes."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.analysis import bloch
from granular_wsl.integrate import Solver, simulate
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import DesignSpec, design_chain

MAT = Material(density=2187.0, youngs_modulus=7.2e10, poisson_ratio=0.17, radius=9e-3, height=18e-3)
BND = Boundary(k_actuator=4.2e7, k_wall=1.5e8)
EXC = GaussianPulse(amplitude_m=1e-9, f_center_hz=18e3, fwhm_s=0.82e-3)


@pytest.fixture(scope="module")
def chain():
    return design_chain(DesignSpec("t", "linear", 19.2e3, 16.5e3, graded_contacts="odd"), MAT, 100.0, BND)


def test_modal_response_matches_integrator(chain) -> None:
    """Closed-form modal solution vs DOP853 on the same linearised damped chain (Eq. 5): the
    compiled one (SciPy's DOP853 on the Python right-hand side took ~100 s here for the same
    check; the compiled one takes SciPy's steps, tests/unit/integrate/test_dop853.py)."""
    sim = simulate(chain, EXC, Model("linear", 12.5e-3), Solver("dop853-numba", 1e-10, 1e-10), 4e-3)
    sel = sim.t >= EXC.end_s
    u, v = bloch.modal_response(chain, EXC, 12.5e-3, sim.t[sel])
    # trapezoid quadrature at 1 us of an 18 kHz integrand: relative error ~1e-5
    assert np.max(np.abs(v - sim.v[sel])) < 1e-4 * np.max(np.abs(sim.v))
    assert np.max(np.abs(u - sim.u[sel])) < 1e-4 * np.max(np.abs(sim.u))


def test_energy_conserved_undamped_after_pulse(chain) -> None:
    """sum_n E_n is the exact energy of the linear chain: constant without damping."""
    t = np.arange(EXC.end_s, EXC.end_s + 3e-3, 2e-6)
    u, v = bloch.modal_response(chain, EXC, None, t)
    total = bloch.particle_energy(chain, u, v).sum(axis=1)
    assert np.ptp(total) < 1e-9 * total.mean()


def test_localisation_range_and_centre_synthetic() -> None:
    e = np.zeros((3, 10))
    e[:, 3:6] = [1.0, 8.0, 2.0]  # particles 4-6 hold everything: 9 %, 73 %, 18 %
    assert bloch.localisation_range(e, 0.95) == (4, 6)
    assert bloch.localisation_range(e, 0.9) == (5, 6)  # 91 %; (4, 5) holds only 82 %
    assert bloch.localisation_range(e, 0.7) == (5, 5)
    np.testing.assert_allclose(bloch.energy_centre(e), (4 + 40 + 12) / 11)


def test_periodogram_recovers_known_period() -> None:
    t = np.arange(0, 30e-3, 5e-6)
    x = 12 + 2 * np.cos(2 * np.pi * 437.0 * t + 0.3) * np.exp(-t / 25e-3)
    r = bloch.bo_period_from_centre(t, x, 2e-3)
    # the padded, refined periodogram peak is off by < 1e-3 of the Rayleigh bin 1/T_w (the side
    # lobes of the image at -f and of the removed trend; measured 3e-6 bin here; see
    # test_uncertainty_analysis.py), i.e. 8e-5 of the period here, 1/500 of the stated uncertainty
    assert abs(1 / r.period_s - 437.0) < 1e-3 / r.record_s
    assert abs(r.period_s - 1 / 437.0) < r.uncertainty_s


def test_bo_period_equals_inverse_spacing_of_dominant_modes(chain) -> None:
    """The energy-centre period of the simulated response equals 1/Delta f of the dominant
    eigenmode pair (two independent routes: time series vs eigenvalues)."""
    t = np.arange(EXC.end_s, 30e-3, 5e-6)
    u, v = bloch.modal_response(chain, EXC, 12.5e-3, t)
    r = bloch.analyse(chain, EXC, bloch.Record(t, u, v))
    # the centre's periodogram peak is the dominant line pulled by its neighbours: the method's
    # error is the worst-case pull of the next lines of the slow spectrum (|c_i c_j X_ij|, at
    # any phase) through the Hann kernel, computed from the modes (1.3 % here: lines of 28 %
    # and 25 % of the dominant one at -1.5 and +2.7 Rayleigh bins); measured 0.50 %
    bound = _blend_bound_hz(chain, r)
    assert 0 < bound < 0.5 * (1 / r.period.record_s)  # less than the stated half-bin uncertainty
    assert abs(1 / r.period.period_s - 1 / r.modal.period_s) <= bound
    assert r.period.period_s == pytest.approx(r.modal.period_s, abs=r.period.uncertainty_s)
    # and the dominant pair is adjacent in frequency: a ladder step, not a double one
    assert r.modal.mode_high - r.modal.mode_low == 1


def _blend_bound_hz(chain, r: bloch.BOAnalysis, n_lines: int = 3) -> float:
    """Largest shift of the Hann periodogram peak of the dominant slow line caused by the next
    ``n_lines - 1`` lines of the energy-centre spectrum at their worst phases (Hz)."""
    from granular_wsl.physics.linear import eigenmodes

    modes = eigenmodes(chain)
    c = r.modal.amplitude
    n = np.arange(1, chain.n_particles + 1)
    a = np.triu(np.abs(np.outer(c, c) * (modes.shapes.T @ (n[:, None] * modes.shapes))), 1)
    top = np.argsort(a.ravel())[::-1][:n_lines]
    amp = a.ravel()[top] / a.ravel()[top[0]]
    i, j = np.unravel_index(top, a.shape)
    rayleigh = 1.0 / r.period.record_s
    dist = (np.abs(modes.freq_hz[j] - modes.freq_hz[i]) - 1.0 / r.modal.period_s) / rayleigh  # bins

    def kern(nu):
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.sinc(nu) / (1.0 - nu**2)
        return np.where(np.isclose(np.abs(nu), 1.0), 0.5, k)

    nu = np.linspace(-0.5, 0.5, 2001)
    worst = 0.0
    phases = np.linspace(0.0, 2 * np.pi, 24, endpoint=False)
    for ph in np.array(np.meshgrid(*[phases] * (n_lines - 1))).reshape(n_lines - 1, -1).T:
        s = kern(nu) + sum(a_k * np.exp(1j * p_k) * kern(nu - d_k) for a_k, p_k, d_k in zip(amp[1:], ph, dist[1:]))
        worst = max(worst, abs(float(nu[np.argmax(np.abs(s))])))
    return worst * rayleigh


def test_bo_row_other_fractions_nest(chain) -> None:
    """The shortest run holding a larger energy fraction is never shorter (widths are monotonic
    in the fraction; the runs themselves need not be nested)."""
    t = np.arange(EXC.end_s, 20e-3, 5e-6)
    u, v = bloch.modal_response(chain, EXC, 12.5e-3, t)
    row = bloch.bo_row(chain, EXC, bloch.Record(t, u, v), other_fractions=(0.8, 0.95))
    w80 = row["loc_last_80"] - row["loc_first_80"]
    w90 = row["loc_last_particle"] - row["loc_first_particle"]
    w95 = row["loc_last_95"] - row["loc_first_95"]
    assert w80 <= w90 <= w95
    e = bloch.particle_energy(chain, u, v).mean(axis=0)
    for pct, frac in ((80, 0.8), (95, 0.95)):  # each run really holds its fraction
        a, b = row[f"loc_first_{pct}"], row[f"loc_last_{pct}"]
        assert e[a - 1:b].sum() >= frac * e.sum() * (1 - 1e-12)


# ------------------------------------------------------------------ many chains at once
def _stack(chains):
    from granular_wsl.physics.linear import ChainStack, stacked_eigenmodes

    st = ChainStack.of(chains)
    return st, stacked_eigenmodes(st)


@pytest.fixture(scope="module")
def chains():
    # three designs besides the paper's: other profiles, graded contacts and soft angles
    specs = [DesignSpec("a", "linear", 19.2e3, 16.5e3, graded_contacts="odd"),
             DesignSpec("b", "linear", 17e3, 21e3, graded_contacts="even", soft_angle_deg=60.0),
             DesignSpec("c", "quadratic", 22e3, 20e3, 17e3, graded_contacts="odd", soft_angle_deg=40.0)]
    return [design_chain(s, MAT, 100.0, BND) for s in specs]


def test_uniform_transform_equals_the_direct_sum() -> None:
    # blocked e^{-i w (aB + b) h} = e^{-i w aBh} e^{-i w bh}: a few ulp per term; the sum's rounding
    # is that of ~3000 terms, so compare with the direct sum to 1e-13 of sum |g|
    rng = np.random.default_rng(3)
    g = rng.normal(size=3281)
    w = 2 * np.pi * rng.uniform(0, 4e4, size=(7, 3))
    direct = np.exp(-1j * np.multiply.outer(w, np.arange(g.size) * 1e-6)) @ g
    assert np.max(np.abs(bloch.uniform_transform(g, 1e-6, w) - direct)) < 1e-13 * np.abs(g).sum()


def test_drive_spectrum_equals_the_quadrature(chain) -> None:
    from granular_wsl.physics.excitation import actuator_displacement

    f = np.linspace(0.0, 40e3, 41)
    t = np.arange(0.0, EXC.end_s + 0.5e-6, 1e-6)
    ref = np.abs(np.exp(-2j * np.pi * np.outer(f, t)) @ actuator_displacement(EXC, t)) * 1e-6
    assert np.max(np.abs(bloch.drive_spectrum(EXC, f) - ref)) < 1e-12 * ref.max()


def test_modal_response_stack_equals_modal_response(chains) -> None:
    # the same closed form; the phase w t of a 30 ms record is rounded to ~1e-13 rad in either
    # path and the modal sum cancels (a localised response from modes of similar size): 1e-9 of max
    st, modes = _stack(chains)
    t = np.arange(EXC.end_s, 30e-3, 1e-5)
    u, v = bloch.modal_response_stack(st, modes, EXC, 12.5e-3, t)
    e = bloch.particle_energy_stack(st, u, v)
    for m, ch in enumerate(chains):
        u1, v1 = bloch.modal_response(ch, EXC, 12.5e-3, t)
        assert np.max(np.abs(u[m].T - u1)) < 1e-9 * np.max(np.abs(u1))
        assert np.max(np.abs(v[m].T - v1)) < 1e-9 * np.max(np.abs(v1))
        e1 = bloch.particle_energy(ch, u1, v1)
        assert np.max(np.abs(e[m].T - e1)) < 2e-9 * np.max(e1)
        np.testing.assert_allclose(bloch.energy_centres(e)[m], bloch.energy_centre(e1), rtol=1e-9)


def test_stacked_ranges_pairs_and_periods(chains) -> None:
    rng = np.random.default_rng(5)
    e = rng.exponential(size=(40, 21)) ** 3
    e[0] = 0.0
    e[0, 3:6] = [1.0, 8.0, 2.0]  # the synthetic case above
    e[1, :] = 1.0  # every run of a width ties: the first wins
    first, last = bloch.localisation_ranges(e, 0.9)
    assert [bloch.localisation_range(r[None, :], 0.9) for r in e] == list(zip(first, last))
    st, modes = _stack(chains)
    lo, hi = bloch.bo_pairs(st, modes, bloch.drive_spectrum(EXC, modes.freq_hz))
    for m, ch in enumerate(chains):
        ref = bloch.bo_from_modes(ch, EXC)
        assert (lo[m], hi[m]) == (ref.mode_low, ref.mode_high)
        # T_B = 1 / (f_high - f_low) of the pair, as the stacked design evaluation forms it
        # (studies.linear_response's bo_period_eigen_s) from the stacked eigensolver's frequencies:
        # those agree with the single chain's to ~1e-14 relative, which f / df ~ 50 amplifies in df
        df = modes.freq_hz[m, hi[m]] - modes.freq_hz[m, lo[m]]
        assert ref.period_s == pytest.approx(1.0 / df, rel=1e-10) and df > 0
    # the periodogram of each row: as scipy.signal.periodogram (the test above, and rows alike)
    t = np.arange(0, 30e-3, 5e-6)
    x = np.array([12 + 2 * np.cos(2 * np.pi * f * t + 0.3) * np.exp(-t / 25e-3) for f in (437.0, 812.0, 1503.0)])
    p = bloch.bo_periods_from_centres(t, x, 2e-3)
    for r, f in zip(range(3), (437.0, 812.0, 1503.0)):
        assert abs(p.period_s[r] - 1 / f) < p.uncertainty_s[r]
        alone = bloch.bo_period_from_centre(t, x[r], 2e-3)
        assert alone.period_s == p.period_s[r] and alone.uncertainty_s == p.uncertainty_s[r]


def test_periodogram_equals_scipys(chain) -> None:
    # the same detrend, window, padding and density scaling as scipy.signal.periodogram in another
    # order: the refined peak agrees to rounding (1e-12 relative), on a modal response's centre
    import math

    import scipy

    t = np.arange(EXC.end_s, 30e-3, 5e-6)
    u, v = bloch.modal_response(chain, EXC, 12.5e-3, t)
    x = bloch.energy_centre(bloch.particle_energy(chain, u, v))
    dt = float(np.median(np.diff(t)))
    nfft = int(2 ** math.ceil(math.log2(x.size * 64)))
    f, p = scipy.signal.periodogram(x, fs=1.0 / dt, window="hann", nfft=nfft, detrend="linear")
    band = np.flatnonzero((f >= 100.0) & (f <= 3000.0))
    i = int(band[np.argmax(p[band])])
    a, b, c = np.log(p[i - 1:i + 2])
    ref = 1.0 / (f[i] + 0.5 * (a - c) / (a - 2 * b + c) * (f[1] - f[0]))
    assert bloch.bo_period_from_centre(t, x, EXC.end_s).period_s == pytest.approx(ref, rel=1e-12)
