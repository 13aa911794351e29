"""Linear analysis, Eqs. (5)-(6): eigenmodes vs the paper's WSLs, band edges, dispersion."""
import numpy as np
import pytest

from granular_wsl.analysis.wsl import pick_wsl_from_modes
from granular_wsl.analysis.wsl_table import parse_particles
from granular_wsl.physics.chain import dimer_band_edges, local_band_edges
from granular_wsl.physics.linear import (
    dimer_dispersion,
    eigenmodes,
    max_frequency_hz,
    stiffness_matrix,
)


def test_eigenmodes_solve_the_generalised_problem(paper_chain):
    modes = eigenmodes(paper_chain)
    K = stiffness_matrix(paper_chain)
    w2 = (2 * np.pi * modes.freq_hz) ** 2
    resid = K @ modes.shapes - paper_chain.mass * modes.shapes * w2
    assert np.max(np.abs(resid)) < 1e-6 * np.max(np.abs(K))
    assert np.allclose(modes.shapes.T @ modes.shapes, np.eye(paper_chain.n_particles), atol=1e-12)


def test_max_frequency_is_the_top_eigenfrequency(paper_chain):
    # the O(N) bisection used for every run's tolerance scale against the full eigensolver
    assert max_frequency_hz(paper_chain) == pytest.approx(eigenmodes(paper_chain).freq_hz.max(), rel=1e-14)


def test_eigen_wsl_match_paper_within_half_percent(paper_chain, paper_wsl):
    peaks = pick_wsl_from_modes(eigenmodes(paper_chain), local_band_edges(paper_chain))
    ref = paper_wsl[paper_wsl.source == "numerical"].set_index("label")
    got = {p.label: p for p in peaks}
    assert set(ref.index) <= set(got)
    for label, row in ref.iterrows():
        # issue 2: within 0.5 % of the paper's numerical WSL frequencies
        assert got[label].freq_hz == pytest.approx(row.freq_hz, rel=5e-3)
        if isinstance(row.peak_particles, str):
            assert got[label].peak_particles == parse_particles(row.peak_particles)


def test_band_edges_bracket_the_wsl(paper_chain):
    be = local_band_edges(paper_chain)
    peaks = pick_wsl_from_modes(eigenmodes(paper_chain), be)
    # each WSL lies inside the optical band of the unit cell it is localised on
    for p in peaks:
        j = int(round(p.centre_particle))
        cell = np.flatnonzero(be["center_particle"] == j)
        cell = cell[0] if cell.size else int(np.argmin(abs(be["center_particle"] - j)))
        lo = min(be["f_b_hz"][max(cell - 1, 0)], be["f_b_hz"][cell])
        hi = max(be["f_c_hz"][max(cell - 1, 0)], be["f_c_hz"][cell])
        assert lo <= p.freq_hz <= hi


def test_dispersion_edges_equal_eq6():
    ks, kh, m = 1.95e7, 2.39e7, 0.01
    d = dimer_dispersion(ks, kh, m)
    wa, wb, wc = dimer_band_edges(ks, kh, m)
    assert d["acoustic_hz"][-1] == pytest.approx(wa / (2 * np.pi), rel=1e-12)
    assert d["optical_hz"][-1] == pytest.approx(wb / (2 * np.pi), rel=1e-12)
    assert d["optical_hz"][0] == pytest.approx(wc / (2 * np.pi), rel=1e-12)


def test_dimer_band_edges_need_ordered_stiffness():
    with pytest.raises(ValueError, match="k_soft <= k_hard"):
        dimer_band_edges(2.0, 1.0, 1.0)


def test_paper_used_the_axis_ratio_approximation(config, material, paper_wsl):
    # With Johnson's exact eccentricity the WSLs fall 0.9-2.5 % below the paper's values, with
    # the paper's approximation 0.1-0.2 %: the approximation is what the paper computed.
    from granular_wsl.physics.chain import build_chain
    from granular_wsl.physics.params import Boundary

    ref = paper_wsl[paper_wsl.source == "numerical"].set_index("label")["freq_hz"]
    for model, lo, hi in (("approx", 0.0, 5e-3), ("exact", 5e-3, 5e-2)):
        chain = build_chain("paper", config["chains"]["paper"]["angles_deg"], material,
                            config["precompression_N"], Boundary.from_config(config["boundary"]), model)
        got = {p.label: p.freq_hz for p in pick_wsl_from_modes(eigenmodes(chain), local_band_edges(chain))}
        for label in ref.index:
            assert lo <= abs(got[label] / ref[label] - 1) < hi, (model, label)
