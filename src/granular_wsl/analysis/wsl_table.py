"""Tabulation of WSL peaks: per-scene rows and the comparison with the paper's values."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .errors import solver_error_hz
from .wsl import WSLPeak

COLUMNS = ["scene", "label", "source", "freq_hz", "freq_uncertainty_hz", "peak_particles",
           "participation_number", "centre_particle"]


def format_particles(particles: Sequence[int]) -> str:
    """Particles as '2;3' (1-based)."""
    return ";".join(str(int(p)) for p in particles)


def parse_particles(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in str(text).split(";") if x.strip())


def peaks_to_rows(scene: str, source: str, peaks: Sequence[WSLPeak]) -> pd.DataFrame:
    rows = [{"scene": scene, "label": p.label, "source": source, "freq_hz": p.freq_hz,
             "freq_uncertainty_hz": p.freq_uncertainty_hz,
             "peak_particles": format_particles(p.peak_particles),
             "participation_number": p.participation, "centre_particle": p.centre_particle}
            for p in peaks]
    return pd.DataFrame(rows, columns=COLUMNS)


def assemble_wsl_table(tables: Sequence[pd.DataFrame], paper: pd.DataFrame,
                       paper_ref: Mapping[str, str | None],
                       work_precision: Sequence[Mapping[str, Any]] | None = None) -> pd.DataFrame:
    """Concatenate per-scene WSL rows and add paper_freq_hz, rel_error (freq/paper - 1),
    paper_peak_particles for scenes that name a ``paper_ref`` source in ``paper``.

    Uncertainty of PSD rows: ``resolution_uncertainty_hz`` (half a PSD bin, from the picker)
    plus ``solver_error_hz``, the WSL-frequency error of the run's method and rtol in the
    work-precision report (``analysis.errors.solver_error_hz``; measured on the paper's chain, an
    estimate for other chains; NaN where the report has no such method or tolerance);
    ``freq_uncertainty_hz`` is their sum. Eigen rows have no time integration: solver error 0.
    """

    frames = [t for t in tables if len(t)]
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=COLUMNS)
    table["resolution_uncertainty_hz"] = table["freq_uncertainty_hz"].astype(float)
    errs = []
    for _, r in table.iterrows():
        if r["source"] != "psd":
            errs.append(0.0)
        elif work_precision is None:
            errs.append(np.nan)
        else:
            try:
                errs.append(solver_error_hz(work_precision, str(r["solver"]), float(r["rtol"])))
            except ValueError:
                errs.append(np.nan)
    table["solver_error_hz"] = errs
    table["freq_uncertainty_hz"] = table["resolution_uncertainty_hz"] + table["solver_error_hz"]
    ref = paper.set_index(["source", "label"])
    pf, pp = [], []
    for _, r in table.iterrows():
        src = paper_ref.get(r["scene"])
        key = (src, r["label"])
        if src is not None and key in ref.index:
            pf.append(float(ref.loc[key, "freq_hz"]))
            pp.append(str(ref.loc[key, "peak_particles"]) if "peak_particles" in ref.columns else "")
        else:
            pf.append(np.nan)
            pp.append("")
    table["paper_freq_hz"] = pf
    table["rel_error"] = table["freq_hz"].astype(float) / table["paper_freq_hz"] - 1.0
    table["paper_peak_particles"] = [("" if (isinstance(x, float) or x == "nan") else x) for x in pp]
    return table.sort_values(["scene", "source", "label"], kind="stable").reset_index(drop=True)
