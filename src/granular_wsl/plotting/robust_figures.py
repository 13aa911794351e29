"""Figure of the robust Fig. 5 design study (``studies.robust_design``): tables in, figure out."""
from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .style import figure, panel_label

ROLE_LABELS = {"fit_exact": "fit, exact angles", "fit_rounded": "fit, rounded", "robust": "robust, rounded"}
ROLE_COLORS = {"fit_exact": "0.6", "fit_rounded": "C0", "robust": "C3"}


def robust_design_figure(summary: pd.DataFrame, samples: pd.DataFrame) -> Figure:
    """One row per family: (left) the Monte Carlo distribution of T_B for each design and angle
    resolution r (box: quartiles, whiskers: 5-95 %, log scale; grey band: the claim +-5 %); (right) the
    share of chains whose T_B lies within 5 % of the claim (open) and that meet the whole claim,
    T_B and localisation range (filled), with binomial standard errors."""
    families = list(dict.fromkeys(summary["family"]))
    fig, axes = figure(2, len(families), width="double", aspect=0.36 * len(families))
    axes = np.atleast_2d(axes)
    roles = [r for r in ROLE_LABELS if r in set(summary["role"])]
    res = sorted(set(summary["resolution_deg"]))
    w = 0.8 / len(roles)
    for k, fam in enumerate(families):
        a, b = axes[k]
        s = summary[summary["family"] == fam]
        claim = float(s["claim_bo_period_s"].iloc[0]) * 1e3
        pw = 0.05
        a.axhspan(claim * (1 - pw), claim * (1 + pw), color="0.88", lw=0)
        a.axhline(claim, color="black", lw=0.6)
        for i, r in enumerate(res):
            for j, role in enumerate(roles):
                x = samples[(samples["family"] == fam) & (samples["role"] == role) & (samples["resolution_deg"] == r)]
                pos = i + (j - (len(roles) - 1) / 2) * w
                bp = a.boxplot(x["bo_period_s"].to_numpy() * 1e3, positions=[pos], widths=0.8 * w, whis=(5, 95),
                               showfliers=False, patch_artist=True)
                for patch in bp["boxes"]:
                    patch.set_facecolor(ROLE_COLORS[role])
                    patch.set_alpha(0.7)
                row = s[(s["role"] == role) & (s["resolution_deg"] == r)].iloc[0]
                b.bar(pos, row["frac_period_within_5pct"], width=0.8 * w, color="none", edgecolor=ROLE_COLORS[role],
                      label=f"{ROLE_LABELS[role]}: T_B within 5 %" if (i == 0 and k == 0) else None)
                b.bar(pos, row["frac_all_claim"], width=0.8 * w, yerr=row["frac_all_claim_se"], capsize=1.5,
                      color=ROLE_COLORS[role], error_kw={"lw": 0.6},
                      label=f"{ROLE_LABELS[role]}: whole claim" if (i == 0 and k == 0) else None)
        for ax in (a, b):
            ax.set_xticks(range(len(res)), [f"r = {r:g}°" for r in res])
            ax.set_xlabel("angle resolution r (deg); errors uniform in ±r/2")
        a.set_yscale("log")
        a.set_ylabel(f"{fam}: T_B (ms), log scale")
        b.set_ylabel(f"{fam}: share of chains (1)")
        b.set_ylim(0, 1)
        panel_label(a, "abcdefgh"[2 * k])
        panel_label(b, "abcdefgh"[2 * k + 1])
    axes[0, 1].legend(fontsize=5, ncol=1, loc="upper right")
    return fig
