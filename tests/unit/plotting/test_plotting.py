"""Figure style module: provenance stamps in PNG/PDF, paper sizes, labelled panels."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import Normalize

from granular_wsl import plotting as pl

PROV = {"config_hash": "0123456789abcdef", "package_version": "9.9.9-test"}


def test_backend_is_agg() -> None:
    import matplotlib

    assert matplotlib.get_backend().lower() == "agg"


def test_save_stamps_config_hash_and_version(tmp_path: Path) -> None:
    fig, ax = pl.figure(width="single")
    assert fig.get_size_inches()[0] == pytest.approx(pl.SINGLE_COLUMN_IN)
    ax.plot([0, 1], [0, 1])
    png, pdf = pl.save(fig, [tmp_path / "f.png", tmp_path / "f.pdf"], PROV, title="test")
    meta = pl.read_png_metadata(png)
    assert meta["config_hash"] == PROV["config_hash"]
    assert meta["package_version"] == PROV["package_version"]
    raw = pdf.read_bytes()
    assert raw.startswith(b"%PDF")
    assert b"config_hash=0123456789abcdef" in raw and b"package_version=9.9.9-test" in raw
    assert not list(tmp_path.glob(".*.part"))  # atomic: no temp files left


def test_save_rejects_unknown_format(tmp_path: Path) -> None:
    fig, _ = pl.figure()
    with pytest.raises(ValueError, match=r"\.png or \.pdf"):
        pl.save(fig, [tmp_path / "f.svg"], PROV, title="x")


def test_psd_map_log_scale_edges_and_labels() -> None:
    fig, ax = pl.figure(width="double", aspect=0.4)
    freq = np.linspace(0, 40e3, 401)
    psd = np.outer(np.arange(1, 6), 1 + freq) * 1e-12
    norm = pl.log_norm(psd, decades=4)
    assert norm.vmax == pytest.approx(psd.max()) and norm.vmin == pytest.approx(psd.max() * 1e-4)
    edges = {"center_particle": np.arange(2.0, 5.0), "f_a_hz": np.full(3, 8e3),
             "f_b_hz": np.full(3, 15e3), "f_c_hz": np.full(3, 25e3)}
    mesh = pl.psd_map(ax, freq, psd, norm, (5e3, 30e3), edges, [("WSL1", 20e3, 2.5)])
    cb = pl.colorbar(fig, mesh, ax, "PSD ((m/s)$^2$/Hz)")
    assert "kHz" in ax.get_ylabel() and ax.get_xlabel() == "particle"
    assert cb.ax.get_ylabel().startswith("PSD")
    assert ax.get_ylim() == pytest.approx((5.0, 30.0))
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 3  # f_a, f_b, f_c
    assert any(t.get_text() == "WSL1" for t in ax.texts)
    pl.plt.close(fig)


def test_contact_law_marks_each_distinct_chain_angle_once() -> None:
    fig, ax = pl.figure()
    alpha = np.linspace(1, 90, 90)
    chain_alpha = np.array([90, 5, 90, 7.5, 90, 15, 90, 40, 90, 40])
    pl.contact_law(ax, alpha, 1e9 / np.sqrt(np.sin(np.radians(alpha))), chain_alpha,
                   1e9 / np.sqrt(np.sin(np.radians(chain_alpha))))
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert len(markers) == 1 and markers[0].get_xdata().size == 5  # 5, 7.5, 15, 40, 90
    assert "deg" in ax.get_xlabel() and "N/m" in ax.get_ylabel()
    pl.plt.close(fig)


def test_spacetime_marks_localisation_region() -> None:
    fig, ax = pl.figure()
    t = np.arange(5000) * 1e-6
    v = np.random.default_rng(0).normal(size=(t.size, 21))
    mesh = pl.spacetime(ax, t, v, Normalize(0, 3), region=(2, 3))
    assert mesh.get_array().min() >= 0  # |v|
    ys = sorted(ln.get_ydata()[0] for ln in ax.get_lines())
    assert ys == [1.5, 3.5]
    assert ax.get_xlabel() == "time (ms)"
    pl.plt.close(fig)


def _assert_all_axes_labelled(fig) -> None:
    """Every visible data axis has x and y labels with a unit or a dimensionless name, and every
    colour bar has a label: the 'read at a glance' rule of the figures."""
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        if ax.get_label() == "<colorbar>":
            assert ax.get_ylabel() or ax.get_xlabel(), "unlabelled colour bar"
            continue
        assert ax.get_ylabel() or any(o.get_ylabel() for o in ax.get_shared_y_axes().get_siblings(ax)), ax
        assert ax.get_xlabel() or any(o.get_xlabel() for o in ax.get_shared_x_axes().get_siblings(ax)), ax


def test_whole_figures_are_fully_labelled(tmp_path: Path) -> None:
    import pandas as pd

    rng = np.random.default_rng(0)
    n, freq = 21, np.linspace(0, 40e3, 1601)
    psd = rng.lognormal(size=(n, freq.size)) * 1e-12
    edges = {"center_particle": np.arange(2.0, n), "f_a_hz": np.full(n - 2, 1e4),
             "f_b_hz": np.linspace(19e3, 11e3, n - 2), "f_c_hz": np.linspace(21e3, 15e3, n - 2)}
    shape = np.exp(-np.abs(np.arange(n) - 2.0))
    fig = pl.fig3(pl.PSDPanel(freq, psd, [("WSL1", 20e3, 2.5)]), pl.PSDPanel(freq, psd * 1.1, [("WSL1", 20e3, 2.5)]),
                  edges, [("WSL1", shape, shape, (2, 3)), ("WSL2", shape, None, (4, 5))], (5e3, 30e3))
    _assert_all_axes_labelled(fig)
    t = np.arange(3000) * 1e-5
    v = rng.normal(size=(t.size, n)) * 1e-4
    fig4 = pl.fig4([("a", t, v, t, v, (2, 3)), ("b", t, v, None, None, None)])
    _assert_all_axes_labelled(fig4)
    sweep = pd.DataFrame({"snr_db": [10.0, 10.0, 0.0, 0.0], "resolution_hz": 25.0,
                          "success": [True, True, True, False], "n_exp": [3, 3, 3, 2],
                          "n_matched": [3, 3, 3, 2], "particles_match": [True, True, True, False],
                          "max_freq_error_hz": [0.1, 0.2, 1.0, 2.0], "noise_rms_m_per_s": [1e-5, 1e-5, 3e-5, 3e-5],
                          "WSL1_freq_error_hz": [0.1, -0.2, 1.0, np.nan]})
    from granular_wsl.studies.experiment import sweep_summary

    summary = sweep_summary(sweep)
    assert list(summary["snr_db"]) == [10.0, 0.0] and list(summary["first_failure"]) == [False, True]
    assert summary.loc[1, "success_rate"] == 0.5
    fig5 = pl.noise_sweep_figure(summary, sweep)
    _assert_all_axes_labelled(fig5)
    for f in (fig, fig4, fig5):
        pl.plt.close(f)


def test_spacetime_envelope_removes_the_carrier() -> None:
    """A 20 kHz sine of unit amplitude: raw |v| spans [0, 1]; its running max over one period
    is 1 everywhere (to the sampling of the peak, cos(pi f dt) ~ 1 - 2e-3 at 1 MHz)."""
    t = np.arange(5000) * 1e-6
    v = np.sin(2 * np.pi * 20e3 * t)[:, None] * np.ones(3)
    fig, ax = pl.figure()
    raw = pl.spacetime(ax, t, v, Normalize(0, 1)).get_array()
    env = pl.spacetime(ax, t, v, Normalize(0, 1), envelope_s=5e-5).get_array()
    assert raw.min() < 0.1
    assert env.min() > 0.99
    pl.plt.close(fig)


def test_saved_files_are_byte_reproducible(tmp_path: Path) -> None:
    """No creation date or random ids in the files: the same figure saves to the same bytes."""
    out = []
    for k in range(2):
        fig, ax = pl.figure()
        ax.pcolormesh(np.arange(12.0).reshape(3, 4), rasterized=True)
        ax.set_xlabel("x (m)")
        out.append(pl.save(fig, [tmp_path / f"r{k}.png", tmp_path / f"r{k}.pdf"], PROV, title="repro"))
    for a, b in zip(*out):
        assert a.read_bytes() == b.read_bytes(), a.suffix


def test_velocity_centre_is_the_energy_weighted_particle() -> None:
    # v_2 = sin, v_4 = sqrt(3) sin: kinetic energies 1 : 3, centre (2*1 + 4*3) / 4 = 3.5 at every time
    # once the window holds whole carrier periods (the running mean of sin^2 is then exactly 1/2)
    t = np.arange(4000) * 1e-6
    s = np.sin(2 * np.pi * 20e3 * t)
    v = np.zeros((t.size, 5))
    v[:, 1], v[:, 3] = s, np.sqrt(3.0) * s
    c = pl.paper_figures.velocity_centre(t, v, 1e-4)  # two periods of 50 us
    assert np.allclose(c[100:-100], 3.5, rtol=1e-9)
    v[:2000, 3] = 0.0  # the energy jumps from particle 2 alone to the mix
    c = pl.paper_figures.velocity_centre(t, v, 1e-4)
    assert np.allclose(c[100:1900], 2.0) and np.allclose(c[2100:-100], 3.5)
