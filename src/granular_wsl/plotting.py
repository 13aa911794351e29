"""One figure style for the paper's figures (Figs. 1e, 2, 3, 4; Fig. 5 uses the same helpers).

Agg backend (no display), paper-size figures (J. Appl. Phys. columns: 3.37 in single, 6.69 in
double), one colour map per kind of quantity, and every saved file stamped with the config hash
and package version (PNG tEXt chunks; PDF Subject/Keywords/Creator), so a figure can always be
traced to what made it. Helpers draw on an ``Axes`` and return the artist; they never read files.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from . import __version__  # noqa: E402

SINGLE_COLUMN_IN = 3.37
DOUBLE_COLUMN_IN = 6.69

#: colour maps by quantity: PSD maps (log scale; white = no energy, i.e. the band gaps read
#: as white as in the paper's Fig. 3) and |velocity| space-time maps (dark = at rest)
CMAP_PSD = "magma_r"
CMAP_VELOCITY = "viridis"
#: line colours: simulation, experiment, analytic band edges, chain's chosen angles
COLORS = {"sim": "#1b6ca8", "exp": "#e07b00", "edge": "black", "marker": "#c0142b",
          "acoustic": "#1b6ca8", "optical": "#c0142b", "region": "white", "label": "black"}

STYLE: dict[str, Any] = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "legend.fontsize": 7,
    "legend.frameon": False,
    "axes.linewidth": 0.6,
    "lines.linewidth": 1.2,
    "lines.markersize": 4,
    "xtick.direction": "out",
    "ytick.direction": "out",
    "xtick.major.width": 0.6,
    "ytick.major.width": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 150,
    "savefig.dpi": 300,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,
    "image.cmap": CMAP_PSD,
    "pdf.fonttype": 42,
    "svg.hashsalt": "granular-wsl",
}
plt.rcParams.update(STYLE)


def figure(ncols: int = 1, nrows: int = 1, *, width: str | float = "single", aspect: float = 0.75,
           **subplot_kw: Any) -> tuple[Figure, Any]:
    """New figure with constrained layout; width ``single``/``double`` column or inches,
    height = aspect * width."""
    w = {"single": SINGLE_COLUMN_IN, "double": DOUBLE_COLUMN_IN}.get(width, width) if isinstance(width, str) else float(width)
    if isinstance(w, str):
        raise ValueError(f"figure width must be 'single', 'double' or inches, got {width!r}")
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, aspect * w), layout="constrained", **subplot_kw)
    return fig, axes


def panel_label(ax: Axes, text: str) -> None:
    """Bold (a), (b), ... in the top-left corner, outside the axes."""
    ax.text(-0.02, 1.02, f"({text})", transform=ax.transAxes, ha="right", va="bottom",
            fontweight="bold", fontsize=9)


def colorbar(fig: Figure, mappable: Any, ax: Axes | Sequence[Axes], label: str) -> Any:
    cb = fig.colorbar(mappable, ax=ax, pad=0.02, fraction=0.05, aspect=25)
    cb.set_label(label)
    cb.outline.set_linewidth(0.5)
    return cb


def metadata(provenance: Mapping[str, str], title: str) -> tuple[dict[str, str], dict[str, str | None]]:
    """(PNG metadata, PDF metadata) carrying ``config_hash`` and ``package_version``."""
    h = str(provenance.get("config_hash", "unknown"))
    v = str(provenance.get("package_version", __version__))
    stamp = f"config_hash={h}; package_version={v}"
    png = {"Title": title, "Software": f"granular-wsl {v}", "Description": stamp,
           "config_hash": h, "package_version": v}
    pdf: dict[str, str | None] = {"Title": title, "Subject": stamp, "Keywords": stamp,
                                  "Creator": f"granular-wsl {v}", "CreationDate": None}
    return png, pdf


def save(fig: Figure, paths: Iterable[str | os.PathLike[str]], provenance: Mapping[str, str],
         title: str) -> list[Path]:
    """Save ``fig`` to each path (format from the suffix: .png or .pdf) with provenance metadata,
    atomically (temp file + rename), then close it."""
    png_meta, pdf_meta = metadata(provenance, title)
    out = []
    for p in paths:
        path = Path(p)
        path.parent.mkdir(parents=True, exist_ok=True)
        fmt = path.suffix.lstrip(".").lower()
        if fmt not in ("png", "pdf"):
            raise ValueError(f"figure path {path} must end in .png or .pdf")
        tmp = path.with_name(f".{path.name}.part")
        fig.savefig(tmp, format=fmt, metadata=png_meta if fmt == "png" else pdf_meta)
        os.replace(tmp, path)
        out.append(path)
    plt.close(fig)
    return out


def read_png_metadata(path: str | os.PathLike[str]) -> dict[str, str]:
    """Text chunks of a PNG (to check the provenance stamp)."""
    from PIL import Image

    with Image.open(path) as im:
        return dict(im.text)  # type: ignore[attr-defined]


# ------------------------------------------------------------------------------ panels


def contact_law(ax: Axes, alpha_deg: NDArray[np.float64], beta: NDArray[np.float64],
                chain_alpha_deg: NDArray[np.float64], chain_beta: NDArray[np.float64]) -> None:
    """Fig. 1e: beta(alpha) over (0, 90] deg, the chain's distinct angles as red dots."""
    ax.plot(alpha_deg, beta, color="black", lw=1.0, label=r"Eq. (2)")
    a, i = np.unique(np.round(chain_alpha_deg, 6), return_index=True)
    ax.plot(a, chain_beta[i], "o", color=COLORS["marker"], ms=4, label="chain angles", zorder=3)
    for ai, bi in zip(a, chain_beta[i]):
        ax.annotate(f"{ai:g}°", (ai, bi), textcoords="offset points", xytext=(4, 3), fontsize=6,
                    color=COLORS["marker"])
    ax.set_yscale("log")  # beta diverges like alpha^(-1/2)-ish towards the line contact at 0 deg
    ax.set_xlim(0, 92)
    ax.set_xticks([0, 15, 30, 45, 60, 75, 90])
    ax.set_xlabel(r"contact angle $\alpha$ (deg)")
    ax.set_ylabel(r"$\beta$ (N/m$^{3/2}$)")
    ax.legend(loc="upper right")


def dimer_dispersion(ax: Axes, q: NDArray[np.float64], acoustic_hz: NDArray[np.float64],
                     optical_hz: NDArray[np.float64], edges_hz: tuple[float, float, float]) -> None:
    """Fig. 2a: acoustic and optical bands of a dimer vs reduced wavenumber q a / pi,
    band edges f_a, f_b, f_c of Eq. (6) dotted and labelled."""
    x = q / np.pi
    ax.plot(x, acoustic_hz / 1e3, color=COLORS["acoustic"], label="acoustic")
    ax.plot(x, optical_hz / 1e3, color=COLORS["optical"], label="optical")
    for f, name in zip(edges_hz, (r"$f_a$", r"$f_b$", r"$f_c$")):
        ax.axhline(f / 1e3, color="0.5", lw=0.6, ls=":")
        ax.text(1.01, f / 1e3, name, transform=ax.get_yaxis_transform(), va="center", fontsize=7)
    ax.axhspan(edges_hz[0] / 1e3, edges_hz[1] / 1e3, color="0.92", lw=0, zorder=0)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, edges_hz[2] / 1e3 * 1.1)
    ax.set_xlabel(r"wavenumber $qa/\pi$")
    ax.set_ylabel("frequency (kHz)")
    ax.legend(loc="center left")


def band_edges_along_chain(ax: Axes, particle: NDArray[np.float64], f_a_hz: NDArray[np.float64],
                           f_b_hz: NDArray[np.float64], f_c_hz: NDArray[np.float64]) -> None:
    """Fig. 2b: local band edges (Eq. 6) vs the particle at the centre of each dimer cell; the
    optical band [f_b, f_c] shaded (it tilts where k_h is graded), acoustic band below f_a."""
    ax.fill_between(particle, f_b_hz / 1e3, f_c_hz / 1e3, step="mid", color=COLORS["optical"], alpha=0.25,
                    lw=0, label="optical band")
    ax.fill_between(particle, 0, f_a_hz / 1e3, step="mid", color=COLORS["acoustic"], alpha=0.2, lw=0,
                    label="acoustic band")
    for f, name in ((f_a_hz, r"$f_a$"), (f_b_hz, r"$f_b$"), (f_c_hz, r"$f_c$")):
        ax.step(particle, f / 1e3, where="mid", color="black", lw=0.8, ls="--")
        ax.text(particle[0] - 0.6, f[0] / 1e3, name, va="center", ha="right", fontsize=7)
    ax.set_xlim(particle[0] - 1.5, particle[-1] + 0.5)
    ax.set_ylim(0, float(np.max(f_c_hz)) / 1e3 * 1.08)
    ax.set_xlabel("particle (dimer cell centre)")
    ax.set_ylabel("frequency (kHz)")
    ax.legend(loc="lower right")


def log_norm(*arrays: NDArray[np.float64], decades: float = 6.0) -> LogNorm:
    """Shared log colour scale: the top ``decades`` decades below the largest value of any array."""
    top = max(float(np.nanmax(a)) for a in arrays)
    return LogNorm(vmin=top * 10.0 ** (-decades), vmax=top)


def psd_map(ax: Axes, freq_hz: NDArray[np.float64], psd: NDArray[np.float64], norm: Normalize,
            f_range_hz: tuple[float, float] | None = None,
            edges: Mapping[str, NDArray[np.float64]] | None = None,
            peaks: Sequence[tuple[str, float, float]] = (), max_rows: int = 500) -> Any:
    """Figs. 3a-b: PSD (N x F) as a particle x frequency map, log colour scale ``norm``.

    ``edges``: center_particle, f_a_hz, f_b_hz, f_c_hz (analytic local band edges, dashed black);
    ``peaks``: (label, frequency Hz, centre particle) for the WSL annotations. Above ``max_rows``
    bins in the range, the map shows the maximum over blocks of adjacent bins (display only).
    """
    n = psd.shape[0]
    sel = slice(None)
    if f_range_hz is not None:
        sel = (freq_hz >= f_range_hz[0]) & (freq_hz <= f_range_hz[1])
    f = freq_hz[sel] / 1e3
    z = psd[:, sel]
    block = max(1, f.size // max_rows)
    if block > 1:  # max over blocks of bins: a peak one bin wide stays visible at print size
        m = (f.size // block) * block
        f = f[:m].reshape(-1, block).mean(axis=1)
        z = z[:, :m].reshape(z.shape[0], -1, block).max(axis=2)
    z = np.clip(z, norm.vmin, None)
    mesh = ax.pcolormesh(np.arange(1, n + 1), f, z.T, norm=norm, cmap=CMAP_PSD, shading="nearest",
                         rasterized=True)
    if edges is not None:
        x = np.asarray(edges["center_particle"])
        for key in ("f_a_hz", "f_b_hz", "f_c_hz"):
            ax.plot(x, np.asarray(edges[key]) / 1e3, color=COLORS["edge"], ls="--", lw=0.8)
    for label, fp, centre in peaks:
        ax.annotate(label, (centre + 0.6, fp / 1e3), xytext=(centre + 3.0, fp / 1e3), fontsize=7,
                    color=COLORS["label"], va="center",
                    arrowprops={"arrowstyle": "-", "color": COLORS["label"], "lw": 0.6})
    ax.set_xlim(0.5, n + 0.5)
    if f_range_hz is not None:
        ax.set_ylim(f_range_hz[0] / 1e3, f_range_hz[1] / 1e3)
    ax.set_xlabel("particle")
    ax.set_ylabel("frequency (kHz)")
    return mesh


def mode_shapes(ax: Axes, sim_amp: NDArray[np.float64], exp_amp: NDArray[np.float64] | None,
                title: str, peak_particles: Sequence[int] = ()) -> None:
    """Figs. 3c-d: |amplitude| (normalised) along the chain, simulation vs experiment."""
    x = np.arange(1, sim_amp.size + 1)
    for p in peak_particles:
        ax.axvspan(p - 0.5, p + 0.5, color="0.9", lw=0, zorder=0)
    ax.plot(x, sim_amp, "-o", color=COLORS["sim"], ms=3, label="simulation")
    if exp_amp is not None:
        ax.plot(x, exp_amp, "--s", color=COLORS["exp"], ms=3, mfc="none", label="experiment")
    ax.set_xlim(0.5, sim_amp.size + 0.5)
    ax.set_ylim(0, 1.08)
    ax.set_xlabel("particle")
    ax.set_ylabel("|amplitude| (normalised)")
    ax.set_title(title, loc="right", pad=2)
    ax.legend(loc="upper right")


def spacetime(ax: Axes, t_s: NDArray[np.float64], v: NDArray[np.float64], norm: Normalize,
              region: tuple[int, int] | None = None, t_max_s: float | None = None,
              envelope_s: float = 0.0) -> Any:
    """Figs. 4a-d: |v| (n_t x N) as a time x particle map; ``region`` = (first, last) particle of
    the localisation, bounded by dashed lines. ``envelope_s`` > 0 shows the running maximum of
    |v| over that window (about one carrier period), so the ~20 kHz carrier does not alias into
    stripes at print resolution."""
    keep = slice(None) if t_max_s is None else t_s <= t_max_s
    t = t_s[keep] * 1e3
    a = np.abs(v[keep])
    if envelope_s > 0 and t.size > 1:
        from scipy.ndimage import maximum_filter1d

        width = int(round(envelope_s / (t_s[1] - t_s[0])))
        if width > 1:
            a = maximum_filter1d(a, size=width, axis=0, mode="nearest")
    stride = max(1, a.shape[0] // 2000)  # >= 2000 columns is beyond any printed resolution
    n = v.shape[1]
    mesh = ax.pcolormesh(t[::stride], np.arange(1, n + 1), a[::stride].T, norm=norm, cmap=CMAP_VELOCITY,
                         shading="nearest", rasterized=True)
    if region is not None:
        for y in (region[0] - 0.5, region[1] + 0.5):
            ax.axhline(y, color=COLORS["region"], ls="--", lw=0.9)
    ax.set_ylim(0.5, n + 0.5)
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("particle")
    return mesh


# ------------------------------------------------------------------------------ whole figures


def fig1e(alpha_deg: NDArray[np.float64], beta: NDArray[np.float64], chain_alpha_deg: NDArray[np.float64],
          chain_beta: NDArray[np.float64]) -> Figure:
    """Fig. 1e: the contact law beta(alpha) with the chain's angles."""
    fig, ax = figure(width="single", aspect=0.72)
    contact_law(ax, alpha_deg, beta, chain_alpha_deg, chain_beta)
    return fig


def fig2(disp: Mapping[str, NDArray[np.float64]], dimer_edges_hz: tuple[float, float, float],
         k_soft: float, k_hard: float, edges: Mapping[str, NDArray[np.float64]]) -> Figure:
    """Fig. 2: (a) Bloch dispersion of a dimer (k_s, k_h), (b) local band edges of the graded chain."""
    fig, (a, b) = figure(2, width="double", aspect=0.36, gridspec_kw={"width_ratios": [1, 1.5]})
    dimer_dispersion(a, disp["q"], disp["acoustic_hz"], disp["optical_hz"], dimer_edges_hz)
    a.set_title(f"dimer: $k_s$ = {k_soft / 1e6:.1f}, $k_h$ = {k_hard / 1e6:.1f} MN/m", loc="right", pad=2)
    band_edges_along_chain(b, edges["center_particle"], edges["f_a_hz"], edges["f_b_hz"], edges["f_c_hz"])
    b.set_title("graded chain: tilted optical band", loc="right", pad=2)
    panel_label(a, "a")
    panel_label(b, "b")
    return fig


def fig3(freq_sim: NDArray[np.float64], psd_sim: NDArray[np.float64], freq_exp: NDArray[np.float64] | None,
         psd_exp: NDArray[np.float64] | None, edges: Mapping[str, NDArray[np.float64]],
         peaks_sim: Sequence[tuple[str, float, float]], peaks_exp: Sequence[tuple[str, float, float]],
         shapes: Sequence[tuple[str, NDArray[np.float64], NDArray[np.float64] | None, Sequence[int]]],
         f_range_hz: tuple[float, float], decades: float = 6.0,
         exp_title: str = "synthetic LDV experiment") -> Figure:
    """Fig. 3: (a) PSD map of the simulation, (b) of the experiment, (c)-(d) mode shapes at WSL1/2.

    ``shapes``: (title, sim |amplitude|, exp |amplitude| or None, peak particles) per lower panel.
    """
    fig = plt.figure(figsize=(DOUBLE_COLUMN_IN, 0.78 * DOUBLE_COLUMN_IN), layout="constrained")
    gs = fig.add_gridspec(2, 2, height_ratios=[1.6, 1])
    ax_a, ax_b = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[0, 1])
    sel = (freq_sim >= f_range_hz[0]) & (freq_sim <= f_range_hz[1])
    arrays = [psd_sim[:, sel]]
    if psd_exp is not None and freq_exp is not None:
        arrays.append(psd_exp[:, (freq_exp >= f_range_hz[0]) & (freq_exp <= f_range_hz[1])])
    norm = log_norm(*arrays, decades=decades)
    mesh = psd_map(ax_a, freq_sim, psd_sim, norm, f_range_hz, edges, peaks_sim)
    ax_a.set_title("simulation", loc="right", pad=2)
    if psd_exp is not None and freq_exp is not None:
        psd_map(ax_b, freq_exp, psd_exp, norm, f_range_hz, edges, peaks_exp)
        ax_b.set_title(exp_title, loc="right", pad=2)
    else:
        ax_b.set_axis_off()
    colorbar(fig, mesh, [ax_a, ax_b], r"PSD of $v$ ((m/s)$^2$/Hz)")
    for k, (title, s_amp, e_amp, parts) in enumerate(shapes[:2]):
        ax = fig.add_subplot(gs[1, k])
        mode_shapes(ax, s_amp, e_amp, title, parts)
        panel_label(ax, "cd"[k])
    panel_label(ax_a, "a")
    panel_label(ax_b, "b")
    return fig


def fig4(rows: Sequence[tuple[str, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None,
                              NDArray[np.float64] | None, tuple[int, int] | None]],
         t_max_s: float | None = None, exp_title: str = "synthetic LDV experiment",
         envelope_s: float = 0.0) -> Figure:
    """Fig. 4: |v| space-time maps; one row per pulse scene: (title, t_sim, v_sim, t_exp, v_exp,
    localisation region). Simulation left (a, c), experiment right (b, d); one colour scale per
    row shared by both panels."""
    fig, axes = figure(2, len(rows), width="double", aspect=0.34 * len(rows), sharex=True, sharey=True,
                       squeeze=False)
    for r, (title, ts, vs, te, ve, region) in enumerate(rows):
        top = max(float(np.abs(vs).max()), float(np.abs(ve).max()) if ve is not None else 0.0)
        norm = Normalize(0.0, top)
        mesh = spacetime(axes[r, 0], ts, vs, norm, region, t_max_s, envelope_s)
        axes[r, 0].set_title(f"simulation, {title}", loc="right", pad=2)
        if ve is not None and te is not None:
            spacetime(axes[r, 1], te, ve, norm, region, t_max_s, envelope_s)
            axes[r, 1].set_title(f"{exp_title}, {title}", loc="right", pad=2)
        else:
            axes[r, 1].set_axis_off()
        cb = colorbar(fig, mesh, list(axes[r]), r"$|v|$ (mm/s)")
        cb.formatter = matplotlib.ticker.FuncFormatter(lambda x, _: f"{x * 1e3:g}")
        cb.update_ticks()
        panel_label(axes[r, 0], "abcd"[2 * r])
        panel_label(axes[r, 1], "abcd"[2 * r + 1])
        if r < len(rows) - 1:
            axes[r, 0].set_xlabel("")
            axes[r, 1].set_xlabel("")
        axes[r, 1].set_ylabel("")
    return fig


def noise_sweep_figure(summary: Any, sweep: Any) -> Figure:
    """Noise sweep: (a) fraction of noise draws in which WSL1-3 are all recovered (and the mean
    number of WSLs found) against the SNR; (b) frequency error of each recovered WSL, with the
    PSD bin width for scale. ``summary``/``sweep``: DataFrames of experiment.sweep_summary /
    experiment.noise_sweep."""
    fig, (a, b) = figure(2, width="double", aspect=0.32)
    snr = summary["snr_db"].to_numpy(float)
    a.plot(snr, summary["success_rate"], "-o", color=COLORS["exp"], label="all WSLs recovered")
    a.set_ylabel("fraction of noise draws")
    a.set_ylim(-0.05, 1.05)
    a2 = a.twinx()
    a2.spines["right"].set_visible(True)
    a2.plot(snr, summary["n_exp_mean"], "--s", color=COLORS["sim"], ms=3, mfc="none", label="WSLs found (mean)")
    a2.set_ylabel("WSLs found (mean)", color=COLORS["sim"])
    a2.set_ylim(-0.2, max(4.0, float(summary["n_exp_mean"].max()) + 0.5))
    h1, l1 = a.get_legend_handles_labels()
    h2, l2 = a2.get_legend_handles_labels()
    a.legend(h1 + h2, l1 + l2, loc="center left")
    res = float(sweep["resolution_hz"].iloc[0])
    labels = sorted({c[: -len("_freq_error_hz")] for c in sweep.columns
                     if c.endswith("_freq_error_hz") and c.startswith("WSL")})
    markers = "osd^v"
    for i, lab in enumerate(labels):
        err = sweep[f"{lab}_freq_error_hz"].abs()
        b.plot(sweep["snr_db"], np.maximum(err, 1e-3), markers[i % 5], ms=3, alpha=0.8, label=lab)
    b.axhline(res, color="0.4", ls="--", lw=0.8)
    b.text(0.02, res, f" bin width {res:.0f} Hz", transform=b.get_yaxis_transform(), va="bottom", fontsize=6)
    b.set_yscale("log")
    b.set_ylabel(r"$|f_\mathrm{exp} - f_\mathrm{sim}|$ (Hz)")
    b.legend(loc="lower right", ncols=3)
    lo, hi = float(np.min(snr)), float(np.max(snr))
    pad = 0.04 * (hi - lo)
    for ax in (a, b):
        ax.set_xlabel("SNR (dB)")
        ax.set_xlim(hi + pad, lo - pad)  # inverted: noise grows to the right
    panel_label(a, "a")
    panel_label(b, "b")
    return fig
