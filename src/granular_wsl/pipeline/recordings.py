"""The on-disk format of vibrometer recordings, synthetic or real.

On-disk recording format ``granular-wsl-ldv/1`` (one folder per measurement campaign):

* ``manifest.csv``: one row per recording, columns ``particle`` (1-based, counted from the
  actuator), ``file`` (path relative to the folder), ``beam_angle_deg`` (beam angle from the
  chain axis), ``sampling_rate_hz``, ``n_samples``, ``velocity_units`` (``m/s``, ``mm/s`` or
  ``um/s``), ``trigger_delay_s`` (true delay if known, else empty), ``source``.
* one CSV per recording, e.g. ``particle_01.csv``: optional ``#`` comment lines (ignored by the
  reader; the writer puts the metadata there for humans), then a header ``t_s,v_beam`` and one
  row per sample: time after the actuation trigger in s, velocity along the beam in
  ``velocity_units``.

Real LDV exports converted to this layout go through exactly the same reader, reconstruction, PSD
and peak picking as the synthetic ones.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from ..studies.experiment import VELOCITY_UNITS, Recording
from .io import atomic_path

FORMAT = "granular-wsl-ldv/1"
MANIFEST_COLUMNS = ("particle", "file", "beam_angle_deg", "sampling_rate_hz", "n_samples",
                    "velocity_units", "trigger_delay_s", "source")


# On-disk format granular-wsl-ldv/1 (see the module docstring). Writes are atomic per file; the
# manifest is written last, so a folder with a manifest is complete.

def write_recordings(folder: str | os.PathLike[str], recordings: Sequence[Recording],
                     header: dict[str, object] | None = None) -> Path:
    """Write one CSV per recording plus ``manifest.csv``; returns the manifest path."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    rows = []
    for r in sorted(recordings, key=lambda r: r.particle):
        name = f"particle_{r.particle:02d}.csv"
        lines = [f"# format: {FORMAT}", f"# particle: {r.particle}",
                 f"# beam_angle_deg: {r.beam_angle_deg!r} (from the chain axis)",
                 f"# sampling_rate_hz: {r.sampling_rate_hz!r}",
                 "# columns: t_s = time after the actuation trigger (s); v_beam = velocity along the beam (m/s)",
                 f"# source: {r.source}"]
        lines += [f"# {k}: {v}" for k, v in (header or {}).items()]
        with atomic_path(root / name) as tmp:
            with open(tmp, "w") as f:
                f.write("\n".join(lines) + "\n")
                np.savetxt(f, np.column_stack((r.t_s, r.v_beam_m_per_s)), delimiter=",",
                           fmt="%.10e", header="t_s,v_beam", comments="")
        rows.append({"particle": r.particle, "file": name, "beam_angle_deg": r.beam_angle_deg,
                     "sampling_rate_hz": r.sampling_rate_hz, "n_samples": r.t_s.size,
                     "velocity_units": "m/s", "trigger_delay_s": r.trigger_delay_s, "source": r.source})
    manifest = root / "manifest.csv"
    with atomic_path(manifest) as tmp:
        pd.DataFrame(rows, columns=list(MANIFEST_COLUMNS)).to_csv(tmp, index=False, float_format="%.12g")
    return manifest


def read_recordings(folder_or_manifest: str | os.PathLike[str]) -> list[Recording]:
    """Read a folder in format granular-wsl-ldv/1 (synthetic or real); velocities in m/s."""
    p = Path(folder_or_manifest)
    manifest = p if p.suffix == ".csv" else p / "manifest.csv"
    if not manifest.exists():
        raise FileNotFoundError(f"no LDV manifest at {manifest}: a recordings folder needs manifest.csv "
                                f"with columns {', '.join(MANIFEST_COLUMNS[:4])} (see granular_wsl.pipeline.recordings)")
    man = pd.read_csv(manifest, comment="#")
    need = ["particle", "file", "beam_angle_deg", "sampling_rate_hz"]
    miss = [c for c in need if c not in man.columns]
    if miss:
        raise ValueError(f"{manifest}: missing column(s) {miss}; required: {need}")
    out = []
    for row in man.itertuples(index=False):
        path = manifest.parent / str(row.file)
        units = str(getattr(row, "velocity_units", "m/s"))
        if units == "nan":
            units = "m/s"
        if units not in VELOCITY_UNITS:
            raise ValueError(f"{manifest}: particle {row.particle}: velocity_units {units!r} unknown; "
                             f"use one of {sorted(VELOCITY_UNITS)}")
        data = pd.read_csv(path, comment="#")
        if list(data.columns[:2]) != ["t_s", "v_beam"]:
            raise ValueError(f"{path}: header must start with 't_s,v_beam', got {list(data.columns)}")
        t = data["t_s"].to_numpy(float)
        vb = data["v_beam"].to_numpy(float) * VELOCITY_UNITS[units]
        fs = float(row.sampling_rate_hz)
        if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.isfinite(vb)):
            raise ValueError(f"{path}: needs at least two finite samples")
        if not np.allclose(np.diff(t), 1.0 / fs, rtol=1e-6, atol=1e-12):
            raise ValueError(f"{path}: time step {np.median(np.diff(t)):.6g} s does not match "
                             f"sampling_rate_hz = {fs!r} in {manifest.name}")
        n_declared = getattr(row, "n_samples", None)
        if n_declared is not None and not pd.isna(n_declared) and int(n_declared) != t.size:
            raise ValueError(f"{path}: {t.size} samples but the manifest says n_samples = {int(n_declared)}")
        delay = getattr(row, "trigger_delay_s", float("nan"))
        out.append(Recording(particle=int(row.particle), t_s=t, v_beam_m_per_s=vb,
                             beam_angle_deg=float(row.beam_angle_deg), sampling_rate_hz=fs,
                             trigger_delay_s=float(delay) if not pd.isna(delay) else float("nan"),
                             source=str(getattr(row, "source", "real"))))
    return out
