"""The paper's figures (Figs. 1e, 2, 3, 4, 5) from arrays and tables; builders return a Figure
and never read files (the workflow's scripts read and save)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import matplotlib.ticker
import numpy as np
import pandas as pd
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from numpy.typing import NDArray

from .panels import (
    band_edges_along_chain,
    contact_law,
    dimer_dispersion,
    log_norm,
    mode_shapes,
    psd_map,
    spacetime,
)
from .style import COLORS, DOUBLE_COLUMN_IN, colorbar, figure, panel_label, plt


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


@dataclass(frozen=True)
class PSDPanel:
    """One PSD map of Fig. 3: frequencies (Hz), the PSD along the chain (particles, frequencies),
    (m/s)^2/Hz, and its WSL peaks (label, frequency Hz, centre particle)."""

    freq_hz: NDArray[np.float64]
    psd: NDArray[np.float64]
    peaks: Sequence[tuple[str, float, float]] = ()


def fig3(sim: PSDPanel, exp: PSDPanel | None, edges: Mapping[str, NDArray[np.float64]],
         shapes: Sequence[tuple[str, NDArray[np.float64], NDArray[np.float64] | None, Sequence[int]]],
         f_range_hz: tuple[float, float], decades: float = 6.0,
         exp_title: str = "synthetic LDV experiment") -> Figure:
    """Fig. 3: (a) PSD map of the simulation ``sim``, (b) of the experiment ``exp`` (None: left
    blank), (c)-(d) mode shapes at WSL1/2, over ``f_range_hz`` with ``decades`` of colour scale;
    ``edges``: the local band edges (``physics.chain.local_band_edges``).

    ``shapes``: (title, sim |amplitude|, exp |amplitude| or None, peak particles) per lower panel.
    """
    freq_sim, psd_sim, peaks_sim = sim.freq_hz, sim.psd, sim.peaks
    freq_exp, psd_exp, peaks_exp = (None, None, ()) if exp is None else (exp.freq_hz, exp.psd, exp.peaks)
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



def velocity_centre(t_s: NDArray[np.float64], v: NDArray[np.float64], window_s: float) -> NDArray[np.float64]:
    """Centre of the kinetic energy along the chain, sum_j j v_j^2 / sum_j v_j^2 (particles
    1-based), each sum averaged over a running window of ``window_s`` so the carrier's
    oscillation between kinetic and potential energy cancels; its swing is the Bloch oscillation."""
    e = v**2
    width = max(1, int(round(window_s / (t_s[1] - t_s[0]))))
    kernel = np.ones(width) / width
    num = np.convolve(e @ np.arange(1, v.shape[1] + 1), kernel, mode="same")
    den = np.convolve(e.sum(axis=1), kernel, mode="same")
    return num / np.where(den > 0, den, np.nan)


@dataclass(frozen=True)
class Fig5Inputs:
    """What Fig. 5 draws, one entry per design (column): its chain table (``results/chains/``), name
    and band edges (``results/tables/band_edges_<chain>.csv``), the PSD of its chirp scene
    (``analysis.spectra.PSD``), the simulation of its pulse scene (``integrate.Simulation``) and
    that scene's name; ``bloch``: ``results/tables/bloch_oscillations.csv`` indexed by scene."""

    chains: Sequence[pd.DataFrame]
    chain_names: Sequence[str]
    band_edges: Sequence[pd.DataFrame]
    psds: Sequence[Any]
    sims: Sequence[Any]
    bloch: pd.DataFrame
    pulse_scenes: Sequence[str]


def fig5(inputs: Fig5Inputs, f_range_hz: tuple[float, float], psd_decades: float, t_max_s: float | None,
         raw: bool = False) -> Figure:
    """Fig. 5, tailored Bloch oscillations, one column per design: the graded angles above,
    (a)-(b) the PSD map under the chirp with the analytic band edges (Eq. 6, dashed) and f_c,
    (c)-(d) space-time maps under the GMSP at f_c with the localisation range (90 % energy,
    dashed): the envelope of |v| (running maximum over two carrier periods), the kinetic-energy
    centre (:func:`velocity_centre`, white) and ticks every T_B after the pulse, so the period
    shows at a glance; ``raw=True`` draws |v| itself with its carrier instead. ``bloch``: ``results/tables/bloch_oscillations.csv`` indexed by scene; ``psds`` and
    ``sims`` per column (``analysis.spectra.PSD``, ``integrate.Simulation``); the PSD maps over
    ``f_range_hz`` (Hz) with ``psd_decades`` of colour scale, the space-time maps up to ``t_max_s``."""
    chains, chain_names, band_edges, psds = inputs.chains, inputs.chain_names, inputs.band_edges, inputs.psds
    sims, bloch, pulse_scenes = inputs.sims, inputs.bloch, inputs.pulse_scenes
    ncol = len(chains)
    if ncol == 0 or not (len(pulse_scenes) == len(psds) == len(sims) == len(band_edges) == ncol):
        raise ValueError(f"fig5 needs as many chirp as pulse scenes with product 'fig5', got {ncol} chains and "
                         f"pulse scenes {list(pulse_scenes)}. Fix: list 'fig5' in one of each per design.")
    fig = plt.figure(figsize=(DOUBLE_COLUMN_IN, 0.95 * DOUBLE_COLUMN_IN), layout="constrained")
    grid = fig.add_gridspec(3, ncol, height_ratios=[0.32, 1.0, 0.8])
    norm = log_norm(*(q.psd for q in psds), decades=float(psd_decades))
    for c in range(ncol):
        chain = chains[c]
        cells = band_edges[c][band_edges[c]["is_unit_cell"] == 1]
        top = fig.add_subplot(grid[0, c])
        graded = chain["graded"] == 1 if "graded" in chain else chain["angle_deg"] < 90
        x = chain["contact"][graded] + 0.5  # contact j sits between particles j and j+1
        top.plot(x, chain["angle_deg"][graded], "o-", color=COLORS["marker"], ms=3)
        top.set_xlim(0.5, len(chain) + 1.5)
        top.set_ylabel("angle (deg)")
        top.set_xticklabels([])
        top.set_title(f"{chain_names[c]}: graded angles (soft {chain['angle_deg'][~graded].iloc[0]:g} deg)",
                      loc="right", pad=2, fontsize=7)
        panel_label(top, "ab"[c])
        ax = fig.add_subplot(grid[1, c])
        mesh = psd_map(ax, psds[c].freq_hz, psds[c].psd, norm, tuple(f_range_hz),
                       {k: cells[k].to_numpy() for k in ("center_particle", "f_a_hz", "f_b_hz", "f_c_hz")})
        sc = pulse_scenes[c]
        fc = float(bloch.loc[sc, "f_c_hz"])
        ax.axhline(fc / 1e3, color="0.3", ls=":", lw=0.8)
        ax.text(len(chain) + 1.3, fc / 1e3, r"$f_c$", va="bottom", ha="right", fontsize=7, color="0.3")
        if c == ncol - 1:
            colorbar(fig, mesh, ax, r"PSD of $v$ ((m/s)$^2$/Hz)")
        sim = sims[c]
        ax2 = fig.add_subplot(grid[2, c])
        region = (int(bloch.loc[sc, "loc_first_particle"]), int(bloch.loc[sc, "loc_last_particle"]))
        after = sim.t >= float(bloch.loc[sc, "analysis_start_s"])  # the pulse itself would swamp the BO
        vnorm = Normalize(0.0, float(np.abs(sim.v[after]).max()))
        m2 = spacetime(ax2, sim.t, sim.v, vnorm, region, t_max_s, 0.0 if raw else 2.0 / fc)
        if not raw:
            t0 = float(bloch.loc[sc, "analysis_start_s"])
            t_bo = float(bloch.loc[sc, "bo_period_s"])
            t_end = float(sim.t[-1] if t_max_s is None else min(t_max_s, sim.t[-1]))
            show = after & (sim.t <= t_end)
            ax2.plot(sim.t[show] * 1e3, velocity_centre(sim.t, sim.v, 2.0 / fc)[show], color="white", lw=0.8,
                     label="energy centre")
            if np.isfinite(t_bo) and t_bo > 0:
                for k in range(int((t_end - t0) / t_bo) + 1):
                    ax2.axvline((t0 + k * t_bo) * 1e3, ymin=0.93, ymax=1.0, color="white", lw=1.0)
        ax2.set_title(f"{fc / 1e3:g} kHz: particles {region[0]}-{region[1]}, "
                      f"$T_B$ = {bloch.loc[sc, 'bo_period_s'] * 1e3:.2f} ms", loc="right", pad=2, fontsize=7)
        cb = colorbar(fig, m2, ax2, r"$|v|$ ($\mu$m/s, clipped)" if raw else r"envelope of $|v|$ ($\mu$m/s, clipped)")
        cb.formatter = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v * 1e6:g}")
        cb.update_ticks()
        panel_label(ax2, "cd"[c])
    return fig
