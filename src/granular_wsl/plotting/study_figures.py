"""Figures of the studies beyond the paper (sweeps, calibration, noise, work-precision) in the
house style (``plotting.style``). Builders take tidy tables and return a Figure; they never read files."""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .style import COLORS, figure, panel_label

WSL_COLORS = {"WSL1": "#1b6ca8", "WSL2": "#e07b00", "WSL3": "#2a9d4b"}


def angle_tolerance_figure(table: pd.DataFrame, half_width_deg: float) -> Figure:
    """(a) histogram of WSL shifts for errors uniform in +-half_width (linear modes; triangles:
    nonlinear checks); (b) the shift against the error of each WSL's key contact."""
    sel = np.isclose(table["half_width_deg"], half_width_deg)
    lin = table[sel & (table["method"] == "linear")]
    nl = table[sel & (table["method"] == "nonlinear")]
    fig, (a, b) = figure(2, width="double", aspect=0.36)
    for w, d in lin.groupby("wsl"):
        c = WSL_COLORS.get(w)
        a.hist(100 * d["rel_shift"], bins=30, histtype="step", color=c, label=f"{w} (linear modes)")
        b.scatter(d["key_angle_error_deg"], 100 * d["rel_shift"], s=3, color=c,
                  label=f"{w} (contact {int(d['key_contact'].iloc[0])})")
    for w, d in nl.groupby("wsl"):
        a.plot(100 * d["rel_shift"], np.zeros(len(d)), "v", color=WSL_COLORS.get(w), ms=5,
               label=f"{w} (nonlinear sim)")
    a.set_xlabel("WSL frequency shift from nominal (%)")
    a.set_ylabel("realisations (count)")
    a.set_title(f"contact-angle errors uniform in ±{half_width_deg:g}°", fontsize=8)
    a.legend(fontsize=6)
    b.set_xlabel("angle error of the WSL's key contact (deg)")
    b.set_ylabel("WSL frequency shift (%)")
    b.legend(fontsize=6, markerscale=3)
    panel_label(a, "a")
    panel_label(b, "b")
    return fig


def amplitude_figure(table: pd.DataFrame, summary: pd.DataFrame) -> Figure:
    """(a) WSL frequency shift, (b) largest tensile contact strain (1 = opening), (c) energy
    fraction on the WSL's particles, against the GMSP drive amplitude; dotted: first opening."""
    fig, axes = figure(3, width="double", aspect=0.32)
    a, b, c = axes
    opening = summary.set_index("wsl")["opening_amplitude_interpolated_m"]
    for w, d in table.groupby("wsl"):
        col = WSL_COLORS.get(w)
        x = 1e9 * d["amplitude_m"]
        a.plot(x, 100 * d["rel_shift_vs_linear"], "o-", color=col, ms=3, label=w)
        b.plot(x, d["max_tensile_strain"], "o-", color=col, ms=3, label=w)
        c.plot(x, d["pair_energy_fraction"], "o-", color=col, ms=3, label=w)
        op = float(opening.get(w, np.nan))
        if np.isfinite(op):
            for ax in axes:
                ax.axvline(1e9 * op, color=col, ls=":", lw=0.8)
    b.axhline(1.0, color="black", lw=0.6, ls="--")
    a.set_ylabel("WSL frequency shift (%)")
    b.set_ylabel("max tensile contact strain (1)")
    c.set_ylabel("energy fraction on WSL particles (1)")
    for ax, lab in zip(axes, "abc"):
        ax.set_xscale("log")
        ax.set_xlabel("GMSP drive amplitude (nm)")
        panel_label(ax, lab)
    a.legend(fontsize=6)
    return fig


def calibration_figure(labels: Sequence[str], nominal_hz: np.ndarray, measured_hz: np.ndarray,
                       sigma_hz: np.ndarray, fits: Sequence[tuple[str, np.ndarray, float]]) -> Figure:
    """Measured WSL up-shifts (error bars: sigma) and what each fitted hypothesis gives;
    ``fits``: (name, model_hz, p_value)."""
    fig, ax = figure(1, width="single", aspect=0.8)
    x = np.arange(len(labels))
    ax.errorbar(x, 100 * (measured_hz / nominal_hz - 1), yerr=100 * sigma_hz / nominal_hz, fmt="ks", ms=4,
                capsize=3, label="experiment (±σ)")
    for k, (name, model_hz, p) in enumerate(fits):
        ax.plot(x + 0.08 * (k + 1), 100 * (model_hz / nominal_hz - 1), "o", ms=4, label=f"{name} (p = {p:.2g})")
    ax.set_xticks(x, list(labels))
    ax.set_ylabel("up-shift from the nominal model (%)")
    ax.legend(fontsize=5.5)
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



#: legend names of the work-precision problems (rows' ``problem``)
PROBLEM_LABELS = {"damped": "short chirp, damped", "undamped": "short chirp, undamped",
                  "damped_long": "40 ms, damped"}


def work_precision_figure(rows: Sequence[dict[str, Any]], peers: pd.DataFrame | None = None,
                          scene: str | None = None) -> Any:
    """(a) Log-log error (max relative velocity error) against median CPU time per run, one line
    per method and problem; the loosest tolerance meeting the target error is ringed, the rows that
    run what the scene ``scene`` runs (column ``scene_setting``) are squared. (b), when ``peers`` is given (the table
    of ``benchmarks/peers.py``: columns group, method, error, cpu_s, ratio): each library at the
    loosest tolerance reaching its error target, one chain (circles) and M chains (squares, time
    per batch), ours filled."""
    if peers is None:
        fig, ax = figure(width="double", aspect=0.5)
    else:
        fig, (ax, bx) = figure(2, width="double", aspect=0.45, gridspec_kw={"width_ratios": [1.25, 1]})
    keys = sorted({(r["problem"], r["method"]) for r in rows})
    markers = {"damped": "o", "undamped": "s", "damped_long": "^"}
    for problem, method in keys:
        sel = [r for r in rows if r["problem"] == problem and r["method"] == method]
        sel.sort(key=lambda r: float(r["cpu_s"]))
        ax.loglog([float(r["cpu_s"]) for r in sel], [float(r["error_rel_max"]) for r in sel],
                  marker=markers.get(problem, "o"), ms=3.5, lw=1.0,
                  label=f"{method} ({PROBLEM_LABELS.get(problem, problem)})")
        for r in sel:
            if str(r["chosen_default"]).lower() in ("true", "1"):
                ax.loglog([float(r["cpu_s"])], [float(r["error_rel_max"])], "o", ms=10, mfc="none", mec="k",
                          label=f"loosest rtol meeting the target: {float(r['rtol']):g}")
            if str(r.get("scene_setting", "")).lower() in ("true", "1"):
                ax.loglog([float(r["cpu_s"])], [float(r["error_rel_max"])], "s", ms=8, mfc="none", mec="C3",
                          label=f"scene {scene or ''} runs at rtol = {float(r['rtol']):g} ({PROBLEM_LABELS.get(problem, problem)})")
    ax.set_xlabel("CPU time per run (s, median of the calling thread)")
    ax.set_ylabel("max |v - v_ref| / max |v_ref| (1)")
    ax.grid(True, which="major", lw=0.3)
    if peers is None:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        return fig
    ax.legend(fontsize=4.5, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=2)
    ok = peers[pd.to_numeric(peers["cpu_s"], errors="coerce").notna()]
    for k, (name, d) in enumerate(ok.groupby("method", sort=False)):
        ours = str(name).startswith("ours")
        for _, r in d.iterrows():
            bx.loglog([float(r["cpu_s"])], [float(r["error"])], "s" if r["group"] == "batch" else "o", ms=4.5,
                      color="black" if ours else f"C{k % 10}", mfc=None if ours else "none",
                      label=f"{name} ({r['group']}, {float(r['ratio']):.1f}x ours)")
    bx.set_xlabel("CPU time per call (s, all threads)\n10 ms chirp, benchmarks/peers.py")
    bx.set_ylabel("max |v - v_ref| / max |v_ref| (1)")
    bx.grid(True, which="major", lw=0.3)
    bx.legend(fontsize=4.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    panel_label(ax, "a")
    panel_label(bx, "b")
    return fig



def tolerance_budget_figure(budget: pd.DataFrame, mc: pd.DataFrame) -> Figure:
    """(a) allocated angle tolerance per contact for each target (bars, log scale), for all
    targets together (black ticks) and the cap (dotted); (b) Monte Carlo sigma / first-order
    sigma against the angle sigma for each quantity compared (grey: +-10 %)."""
    fig, (a, b) = figure(2, width="double", aspect=0.4, gridspec_kw={"width_ratios": [1.7, 1]})
    per = budget[budget["quantity"] != "all"]
    qs = list(dict.fromkeys(per["quantity"]))
    comb = budget[budget["quantity"] == "all"].sort_values("contact")
    x = comb["contact"].to_numpy(int)
    w = 0.8 / max(len(qs), 1)
    for k, q in enumerate(qs):
        d = per[per["quantity"] == q].sort_values("contact")
        a.bar(x - 0.4 + w * (k + 0.5), d["tolerance_deg"], width=w, label=q, color=f"C{k}")
    a.plot(x, comb["tolerance_deg"], "_", color="black", ms=7, mew=1.5, label="all targets")
    a.plot(x, comb["cap_deg"], ":", color="black", lw=0.8, label="cap")
    a.set_yscale("log")
    a.set_ylim(top=3 * float(comb["cap_deg"].max()))
    a.set_xticks(x, [f"{c}\n{ang:.3g}" for c, ang in zip(x, comb["angle_deg"])], fontsize=5)
    a.set_xlabel("contact from the actuator (top) and its angle in deg (bottom)")
    a.set_ylabel("allowed angle error, half-width (deg)")
    a.legend(fontsize=5.5, ncol=3, loc="upper center")
    b.axhspan(0.9, 1.1, color="0.9", lw=0)
    for k, (q, d) in enumerate(mc.groupby("quantity", sort=False)):
        b.plot(d["sigma_deg"], d["ratio"], "o-", ms=3, color=f"C{k}", label=q)
    b.axhline(1.0, color="black", lw=0.6)
    b.set_xscale("log")
    b.set_xlabel("angle error σ per contact (deg)")
    b.set_ylabel("Monte Carlo σ / first-order σ (1)")
    b.legend(fontsize=5)
    panel_label(a, "a")
    panel_label(b, "b")
    return fig
