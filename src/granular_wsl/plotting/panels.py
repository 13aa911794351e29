"""Panels of the paper's figures: each draws on an ``Axes`` in the house style
(``plotting.style``) and returns the artist; none reads files."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib.ticker
import numpy as np
import scipy
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm, Normalize
from numpy.typing import NDArray

from .style import CMAP_PSD, CMAP_VELOCITY, COLORS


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
        width = int(round(envelope_s / (t_s[1] - t_s[0])))
        if width > 1:
            a = scipy.ndimage.maximum_filter1d(a, size=width, axis=0, mode="nearest")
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

