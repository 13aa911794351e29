"""Many linear chains at once (granular_wsl.studies.linear_response and the stacks beneath it):
Eq. (2) over an array and the stacked eigenmodes give the bits of build_chain and eigenmodes
chain by chain; the design search's metrics of a stack equal the per-design evaluation of the
base implementation (sampled modal response, SciPy periodogram, complex exponentials), on chains
that are not the paper's (other material, F0, end springs and lengths)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy

from granular_wsl.analysis import bloch
from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.contact import hertz_beta, hertz_beta_array, linear_stiffness
from granular_wsl.physics.excitation import GaussianPulse, actuator_displacement
from granular_wsl.physics.linear import ChainStack, eigenmodes, stacked_eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import DesignSpec, design_angles, evaluate_designs, grid_search
from granular_wsl.studies.linear_response import ChainSetup, pulse_metrics

# not the paper's: a stiffer, lighter glass, another F0 and other end springs
MAT = Material(density=2500.0, youngs_modulus=6.3e10, poisson_ratio=0.22, radius=8e-3, height=15e-3)
BND = Boundary(k_actuator=6.0e7, k_wall=9.0e7)
F0 = 60.0
TAU = 9e-3


def _random_angles(rng: np.random.Generator, m: int, contacts: int) -> np.ndarray:
    a = rng.uniform(2.0, 90.0, size=(m, contacts))
    a[:, ::2] = 90.0 - np.abs(rng.uniform(-1.5, 1.5, size=a[:, ::2].shape))  # near 90 deg, and some at 90
    a[0, ::2] = 90.0
    return a


@pytest.mark.parametrize("contacts", [4, 20, 40, 100])
def test_stacked_chains_have_the_bits_of_chain_by_chain(contacts):
    # hertz_beta_array runs hertz_beta's steps; the stacked eigh reduces each tridiagonal K with
    # identity reflectors and then runs LAPACK's dstedc as eigh_tridiagonal's dstevd does (for
    # N <= 25 its QL branch, beyond it divide and conquer): equal bits, not merely close values.
    rng = np.random.default_rng(contacts)
    ang = _random_angles(rng, 12, contacts)
    chains = [build_chain(f"c{i}", a, MAT, F0, BND) for i, a in enumerate(ang)]
    beta = hertz_beta_array(ang, MAT)
    assert np.array_equal(beta, np.array([c.beta for c in chains]))
    stack = ChainStack(linear_stiffness(beta, F0), MAT.mass, BND.k_actuator, BND.k_wall)
    assert np.array_equal(stack.k, ChainStack.of(chains).k)
    modes = stacked_eigenmodes(stack)
    for i, c in enumerate(chains):
        ref = eigenmodes(c)
        for field in ("freq_hz", "shapes", "freq_uncertainty_hz"):
            assert np.array_equal(getattr(modes[i], field), getattr(ref, field)), (i, field)
        assert modes[i].shapes.flags.f_contiguous == ref.shapes.flags.f_contiguous  # sums then add alike


def test_exact_eccentricity_and_bad_input():
    a = np.array([[3.0, 45.0, 90.0], [7.5, 89.0, 12.0]])
    assert np.array_equal(hertz_beta_array(a, MAT, "exact"), [[hertz_beta(x, MAT, "exact") for x in r] for r in a])
    with pytest.raises(ValueError, match=r"contact angle \[1, 1\] of the array must lie in .* got 0.0"):
        hertz_beta_array(np.array([[10.0, 20.0], [30.0, 0.0]]), MAT)
    with pytest.raises(ValueError, match="eccentricity model must be one of"):
        hertz_beta_array(a, MAT, "elliptic")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="contact 2 of chain 1 is -1.0"):
        ChainStack(np.array([[1e8, 2e8], [1e8, -1.0]]), MAT.mass, BND.k_actuator, BND.k_wall)
    c1 = build_chain("a", [40.0, 90.0], MAT, F0, BND)
    with pytest.raises(ValueError, match="differs from 'a' in length, mass or end springs"):
        ChainStack.of([c1, build_chain("b", [40.0, 90.0, 40.0], MAT, F0, BND)])


# ------------------------------------------------------------------ the base's per-design path
def _periodogram_period(t, centre, t_start, f_min=100.0, f_max=3000.0, pad=16):
    """The base commit's bo_period_from_centre: scipy.signal.periodogram and its peak refinement."""
    sel = t >= t_start
    x = centre[sel]
    dt = float(np.median(np.diff(t)))
    nfft = int(2 ** math.ceil(math.log2(x.size * pad)))
    f, p = scipy.signal.periodogram(x, fs=1.0 / dt, window="hann", nfft=nfft, detrend="linear")
    idx = np.flatnonzero((f >= f_min) & (f <= f_max))
    i = int(idx[np.argmax(p[idx])])
    a, b, c = np.log(p[i - 1:i + 2] + 1e-300)
    den = a - 2 * b + c
    fp = float(f[i]) + (float(0.5 * (a - c) / den) * float(f[1] - f[0]) if den < 0 else 0.0)
    return 1.0 / fp, (1.0 / fp) ** 2 / (2.0 * dt * x.size)


def _per_design(angles, graded, setup):
    """The base commit's evaluate_design: one chain, complex exponentials, sampled response."""
    exc = setup.excitation
    ch = setup.chain(angles)
    modes = eigenmodes(ch)
    t = np.arange(exc.end_s, setup.duration_s + setup.dt_s / 2, setup.dt_s)
    gamma = 0.5 / setup.damping_tau_s
    w = np.sqrt((2 * np.pi * modes.freq_hz) ** 2 - gamma**2)
    s = np.arange(0.0, exc.end_s + 0.5e-6, 1e-6)
    Z = ch.k_actuator * modes.shapes[0] * np.trapezoid(np.exp(np.outer(gamma - 1j * w, s)) * actuator_displacement(exc, s),
                                                       s, axis=1)
    lam = -gamma + 1j * w
    ph = np.exp(np.outer(t, lam))
    u = (np.imag(ph * Z) / (ch.mass * w)) @ modes.shapes.T
    v = (np.imag(ph * (Z * lam)) / (ch.mass * w)) @ modes.shapes.T
    e = bloch.particle_energy(ch, u, v)
    first, last = bloch.localisation_range(e, setup.fraction)
    period, unc = _periodogram_period(t, bloch.energy_centre(e), exc.end_s)
    c = ch.k_actuator * np.abs(modes.shapes[0]) * np.abs(np.exp(-2j * np.pi * np.outer(modes.freq_hz, s))
                                                        @ actuator_displacement(exc, s)) * 1e-6 / ch.mass
    n = np.arange(1, ch.n_particles + 1)
    A = np.abs(np.outer(c, c) * (modes.shapes.T @ (n[:, None] * modes.shapes)))
    np.fill_diagonal(A, 0.0)
    i, j = sorted(np.unravel_index(int(np.argmax(np.triu(A))), A.shape))
    return {"loc_first_particle": first, "loc_last_particle": last, "bo_period_s": period,
            "bo_period_uncertainty_s": unc, "bo_period_eigen_s": 1.0 / (modes.freq_hz[j] - modes.freq_hz[i]),
            "max_graded_angle_deg": float(angles[graded].max())}


@pytest.fixture(scope="module")
def setup():
    return ChainSetup(MAT, F0, BND, GaussianPulse(1.0, 21e3, 7e-4), TAU, 0.025, 0.9, dt_s=1e-5)


@pytest.mark.parametrize("profile,contacts", [("linear", 16), ("quadratic", 24)])
def test_stack_metrics_equal_the_per_design_evaluation(setup, profile, contacts):
    # Integer results (ranges) and the eigenmode period (same pair, same eigenvalue bits) are equal;
    # the energy-centre period differs by rounding: the modal forcing of a mode far from the pulse
    # is a sum of ~3000 terms cancelling to 1e-5 of their sizes, and the phase w t carries ~1e-13 rad
    # at 25 ms in either path; the periodogram's peak refinement then shifts by < 1e-9 relative
    # (base vs stacks on the design search: 4.6e-10 at most), 1e-7 of the period's own uncertainty.
    mid = 22e3 if profile == "quadratic" else None
    specs = [DesignSpec("d", profile, f0, f1, mid, graded_contacts=g, soft_angle_deg=soft, n_contacts=contacts)
             for f0, f1 in ((23e3, 21e3), (22e3, 24e3), (24.5e3, 23.5e3)) for g in ("even", "odd") for soft in (90.0, 60.0)]
    angles = np.array([design_angles(sp, MAT, F0) for sp in specs])
    got = pulse_metrics(angles, [sp.graded_index for sp in specs], setup)
    for sp, a, g in zip(specs, angles, got):
        ref = _per_design(a, sp.graded_index, setup)
        assert (g["loc_first_particle"], g["loc_last_particle"]) == (ref["loc_first_particle"], ref["loc_last_particle"])
        assert g["bo_period_eigen_s"] == ref["bo_period_eigen_s"]
        assert g["bo_period_s"] == pytest.approx(ref["bo_period_s"], rel=1e-8)
        assert g["bo_period_uncertainty_s"] == pytest.approx(ref["bo_period_uncertainty_s"], rel=2e-8)
        assert g["max_graded_angle_deg"] == ref["max_graded_angle_deg"]
        assert g["min_angle_deg"] == float(a.min())


def test_a_stack_is_its_chains_one_by_one(setup):
    # each chain's metrics do not depend on the others of its stack (row by row operations only)
    rng = np.random.default_rng(7)
    ang = _random_angles(rng, 5, 12)
    graded = [np.arange(1, 12, 2)] * 5
    together = pulse_metrics(ang, graded, setup)
    for i in range(5):
        alone = pulse_metrics(ang[i:i + 1], graded[:1], setup)[0]
        assert alone.keys() == together[i].keys()
        assert all(alone[k] == together[i][k] or (math.isnan(alone[k]) and math.isnan(together[i][k])) for k in alone)


def test_grid_search_keeps_infeasible_designs_in_their_place(setup):
    # a design the contact law cannot realise is a row with feasible = 0 and the reason, in grid order,
    # and the others are evaluated together
    base = DesignSpec("g", "linear", 22e3, 21e3, n_contacts=12)
    grid = {"f_b_start_hz": [22e3, 4e6], "f_b_end_hz": [21e3, 23e3], "graded_contacts": ["even", "sideways"]}
    rows = grid_search(base, grid, lambda specs: evaluate_designs(specs, setup))
    assert len(rows) == 8
    assert [r["feasible"] for r in rows] == [1, 0, 1, 0, 0, 0, 0, 0]
    assert rows[1]["reason"].startswith("designs.g.graded_contacts must be one of")
    assert rows[4]["reason"].startswith("designs.g cell 1 (contact 2): got k =") and "Fix" not in rows[4]["reason"]
    assert rows[0]["loc_first_particle"] >= 1 and rows[2]["bo_period_s"] > 0
