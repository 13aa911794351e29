"""The synthetic experiment's WSL peaks against the simulation's: pairs of peaks matched by
frequency (closest first, within a relative distance), the comparison table (with the paper's
numbers beside it where the scene is the paper's system), whether a measurement recovered every
peak, and peaks read back from a WSL table."""
from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from ..analysis.wsl import WSLPeak


def match_peaks(sim: Sequence[WSLPeak], exp: Sequence[WSLPeak], max_rel_distance: float = 0.15
                ) -> list[tuple[WSLPeak, WSLPeak | None]]:
    """Pair each simulated WSL with an experimental one, each experimental peak used once.

    A WSL is identified by where it is localised, not by its frequency alone: the paper's
    experimental ladder sits 7-12 % above the simulated one, so WSL1's nearest experimental
    frequency would be WSL2's. Candidates must share at least one peak particle with the
    simulated WSL (when both list particles) and lie within ``max_rel_distance`` of its
    frequency; among them the same label wins, else the nearest frequency. Labels follow the
    simulation, so a peak lost in noise leaves a gap instead of relabelling the others.
    """
    pairs: list[tuple[WSLPeak, WSLPeak | None]] = []
    used: set[int] = set()
    for s in sim:
        cands = []
        for i, e in enumerate(exp):
            if i in used or abs(e.freq_hz - s.freq_hz) > max_rel_distance * s.freq_hz:
                continue
            if s.peak_particles and e.peak_particles and not set(s.peak_particles) & set(e.peak_particles):
                continue
            cands.append((e.label != s.label, abs(e.freq_hz - s.freq_hz), i))
        best = min(cands)[2] if cands else None
        if best is not None:
            used.add(best)
        pairs.append((s, exp[best] if best is not None else None))
    return pairs


#: the paper's columns of ``experiment_vs_simulation.csv``, empty (NaN) where the paper does not apply
PAPER_COLUMNS = ("paper_sim_freq_hz", "paper_exp_freq_hz", "paper_rel_error")


def comparison_table(sim: Sequence[WSLPeak], exp: Sequence[WSLPeak],
                     paper: pd.DataFrame | None = None, max_rel_distance: float = 0.15,
                     paper_comparison: str | None = None) -> pd.DataFrame:
    """Rows of ``experiment_vs_simulation.csv``: rel_error = (f_exp - f_sim)/f_sim, the paper's
    definition ((22.80 - 20.42)/20.42 = 11.66 %). ``paper``: columns label, paper_sim_freq_hz,
    paper_exp_freq_hz (optional) appended beside ours, with paper_rel_error. ``paper_comparison``:
    why the paper's numbers are (or are not, ``paper`` None) beside these rows
    (``pipeline.scene.paper_comparison``); given, the paper's columns are always present (NaN where
    the paper does not apply) and the reason is the column ``paper_comparison``."""
    rows = []
    for s, e in match_peaks(sim, exp, max_rel_distance):
        rows.append({
            "label": s.label,
            "sim_freq_hz": s.freq_hz,
            "exp_freq_hz": e.freq_hz if e else float("nan"),
            "rel_error": (e.freq_hz - s.freq_hz) / s.freq_hz if e else float("nan"),
            "freq_resolution_hz": 2 * max(s.freq_uncertainty_hz, e.freq_uncertainty_hz if e else 0.0),
            "sim_peak_particles": ";".join(map(str, s.peak_particles)),
            "exp_peak_particles": ";".join(map(str, e.peak_particles)) if e else "",
        })
    df = pd.DataFrame(rows, columns=["label", "sim_freq_hz", "exp_freq_hz", "rel_error", "freq_resolution_hz",
                                     "sim_peak_particles", "exp_peak_particles"])
    if paper is not None:
        ref = paper[["label", "paper_sim_freq_hz", "paper_exp_freq_hz"]].copy()
        ref["paper_rel_error"] = (ref["paper_exp_freq_hz"] - ref["paper_sim_freq_hz"]) / ref["paper_sim_freq_hz"]
        df = df.merge(ref, on="label", how="left")
    elif paper_comparison is not None:
        for col in PAPER_COLUMNS:
            df[col] = np.nan
    if paper_comparison is not None:
        df["paper_comparison"] = paper_comparison
    return df


def paper_reference(wsl_frequencies: pd.DataFrame) -> pd.DataFrame:
    """label, paper_sim_freq_hz, paper_exp_freq_hz from ``data_ref/wsl_frequencies.csv``
    (sources ``numerical`` and ``experimental``), the input ``comparison_table`` expects."""
    num = wsl_frequencies[wsl_frequencies["source"] == "numerical"].set_index("label")["freq_hz"]
    expt = wsl_frequencies[wsl_frequencies["source"] == "experimental"].set_index("label")["freq_hz"]
    return pd.DataFrame({"label": num.index, "paper_sim_freq_hz": num.to_numpy(float),
                         "paper_exp_freq_hz": expt.reindex(num.index).to_numpy(float)})


def peaks_recovered(sim: Sequence[WSLPeak], exp: Sequence[WSLPeak], freq_tol_hz: float,
                    max_rel_distance: float = 0.15) -> dict[str, object]:
    """Did peak picking on the experiment recover the simulation's WSLs? Success: every
    simulated WSL has a partner within ``freq_tol_hz`` with the same peak particles, and no
    extra WSL was found."""
    pairs = match_peaks(sim, exp, max_rel_distance)
    found = [e for _, e in pairs if e is not None]
    errs = [abs(e.freq_hz - s.freq_hz) for s, e in pairs if e is not None]
    same = all(e is not None and e.peak_particles == s.peak_particles for s, e in pairs)
    ok = (len(found) == len(sim) and len(exp) == len(sim) and same
          and all(x <= freq_tol_hz for x in errs))
    return {"n_sim": len(sim), "n_exp": len(exp), "n_matched": len(found),
            "max_freq_error_hz": max(errs) if errs else float("nan"),
            "particles_match": same, "success": ok}


def peaks_from_table(table: pd.DataFrame) -> list[WSLPeak]:
    """WSLPeak objects back from rows of ``results/wsl/*.csv`` / ``wsl_peaks.csv``."""
    out = []
    for r in table.itertuples(index=False):
        parts = tuple(int(x) for x in str(r.peak_particles).split(";") if x.strip() and x != "nan")
        out.append(WSLPeak(label=str(r.label), freq_hz=float(r.freq_hz),
                           freq_uncertainty_hz=float(r.freq_uncertainty_hz), peak_particles=parts,
                           participation=float(getattr(r, "participation_number", np.nan)),
                           centre_particle=float(getattr(r, "centre_particle", np.nan))))
    return out
