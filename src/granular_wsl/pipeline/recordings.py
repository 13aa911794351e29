"""The on-disk format of vibrometer recordings, synthetic or real.

On-disk recording format ``granular-wsl-ldv/1`` (one folder per measurement campaign):

* ``manifest.csv``: one row per recording, columns ``particle`` (1-based whole number, counted
  from the actuator), ``file`` (path relative to the folder), ``beam_angle_deg`` (beam angle from
  the chain axis), ``sampling_rate_hz``, ``n_samples``, ``velocity_units`` (``m/s``, ``mm/s`` or
  ``um/s``), ``trigger_delay_s`` (true delay if known, else empty), ``source`` and, optionally,
  ``sha256`` (hex SHA-256 of the file; the writer fills it, the reader verifies it when present).
* one CSV per recording, e.g. ``particle_01.csv``: optional ``#`` comment lines (ignored by the
  reader; the writer puts the metadata there for humans), then a header ``t_s,v_beam`` and one
  row per sample: time after the actuation trigger in s, velocity along the beam in
  ``velocity_units``. Rows are in time order at the manifest's sampling rate; every channel of a
  folder has the same number of samples and the same time axis.

Real LDV exports converted to this layout go through exactly the same reader, reconstruction, PSD
and peak picking as the synthetic ones. The reader refuses anything else with a
:class:`RecordingError` naming the file, the line or column, the value and the fix.
"""
from __future__ import annotations

import hashlib
import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..studies.experiment import VELOCITY_UNITS, Recording
from .io import atomic_path

FORMAT = "granular-wsl-ldv/1"
MANIFEST_COLUMNS = ("particle", "file", "beam_angle_deg", "sampling_rate_hz", "n_samples",
                    "velocity_units", "trigger_delay_s", "source", "sha256")
REQUIRED_COLUMNS = ("particle", "file", "beam_angle_deg", "sampling_rate_hz")
_SPEC = "see the format granular-wsl-ldv/1 in granular_wsl.pipeline.recordings"


class RecordingError(ValueError):
    """A recordings folder is not valid granular-wsl-ldv/1; the message names file, place and fix."""


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# On-disk format granular-wsl-ldv/1 (see the module docstring). Writes are atomic per file; the
# manifest is written last, so a folder with a manifest is complete.

def write_recordings(folder: str | os.PathLike[str], recordings: Sequence[Recording],
                     header: dict[str, object] | None = None) -> Path:
    """Write one CSV per recording plus ``manifest.csv`` (with each file's sha256); returns the
    manifest path."""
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
                     "velocity_units": "m/s", "trigger_delay_s": r.trigger_delay_s, "source": r.source,
                     "sha256": file_sha256(root / name)})
    manifest = root / "manifest.csv"
    with atomic_path(manifest) as tmp:
        pd.DataFrame(rows, columns=list(MANIFEST_COLUMNS)).to_csv(tmp, index=False, float_format="%.12g")
    return manifest


# ------------------------------------------------------------------------------- reading
def _manifest_path(folder_or_manifest: str | os.PathLike[str]) -> Path:
    p = Path(folder_or_manifest)
    return p if p.suffix == ".csv" else p / "manifest.csv"


def _number(manifest: Path, row: int, col: str, value: Any, *, positive: bool = False,
            integer: bool = False, optional: bool = False) -> float | None:
    """One manifest cell as a finite number (row counted from 1 below the header)."""
    text = "" if value is None or (isinstance(value, float) and math.isnan(value)) else str(value).strip()
    where = f"{manifest}: row {row}, column {col}"
    if text == "":
        if optional:
            return None
        raise RecordingError(f"{where}: empty. Fix: fill in the {col} of every recording ({_SPEC}).")
    try:
        x = float(text)
    except ValueError:
        raise RecordingError(f"{where}: {text!r} is not a number. Fix: write a plain number"
                             f"{' in SI units' if col.endswith(('_s', '_hz', '_deg')) else ''}, "
                             f"e.g. {'1' if integer else '0.0'}.") from None
    if not math.isfinite(x):
        raise RecordingError(f"{where}: {text!r} is not finite. Fix: write a finite number.")
    if integer and not float(x).is_integer():
        raise RecordingError(f"{where}: {text!r} is not a whole number. Fix: write a whole number "
                             f"(particles are counted 1, 2, ... from the actuator).")
    if positive and not x > 0:
        raise RecordingError(f"{where}: got {text!r}; must be > 0. Fix: give the true {col}.")
    return x


def read_manifest(folder_or_manifest: str | os.PathLike[str]) -> pd.DataFrame:
    """The manifest as text cells, checked for the required columns and at least one row."""
    manifest = _manifest_path(folder_or_manifest)
    if not manifest.is_file():
        raise RecordingError(f"no LDV manifest at {manifest}: a recordings folder needs manifest.csv "
                             f"with columns {', '.join(REQUIRED_COLUMNS)} ({_SPEC}). Fix: correct the "
                             "folder in experiment.recordings or add the manifest.")
    try:
        man = pd.read_csv(manifest, comment="#", dtype=str, keep_default_na=False)
    except pd.errors.EmptyDataError:
        raise RecordingError(f"{manifest}: empty file. Fix: write the header "
                             f"{','.join(MANIFEST_COLUMNS)} and one row per recording.") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise RecordingError(f"{manifest}: not a CSV table ({str(err).strip()}). Fix: one header "
                             "line and one comma-separated row per recording.") from None
    man.columns = [str(c).strip() for c in man.columns]
    miss = [c for c in REQUIRED_COLUMNS if c not in man.columns]
    if miss:
        raise RecordingError(f"{manifest}: missing column(s) {miss}; has {list(man.columns)}. Fix: add "
                             f"them; required: {list(REQUIRED_COLUMNS)}.")
    if man.empty:
        raise RecordingError(f"{manifest}: no recordings listed. Fix: one row per particle.")
    return man


def recording_files(folder_or_manifest: str | os.PathLike[str]) -> list[Path]:
    """The manifest and every data file it names (the reader's inputs), in manifest order."""
    manifest = _manifest_path(folder_or_manifest)
    man = read_manifest(manifest)
    out = [manifest]
    for i, name in enumerate(man["file"], start=1):
        name = str(name).strip()
        if not name:
            raise RecordingError(f"{manifest}: row {i}, column file: empty. Fix: name the recording's CSV.")
        out.append(manifest.parent / name)
    return out


def recordings_provenance(folder_or_manifest: str | os.PathLike[str]) -> dict[str, str]:
    """{path relative to the folder: sha256} of the manifest and every file it names."""
    files = recording_files(folder_or_manifest)
    root = files[0].parent
    return {os.path.relpath(f, root): file_sha256(f) for f in files}


def recordings_digest(provenance: dict[str, str]) -> str:
    """One SHA-256 over the ``{file: sha256}`` of :func:`recordings_provenance` (sorted by file)."""
    return hashlib.sha256("".join(f"{k}\t{v}\n" for k, v in sorted(provenance.items())).encode()).hexdigest()


def _read_channel(path: Path) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """(t_s, v_beam as text-parsed floats, file line number of each sample) of one CSV."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such file (named in manifest.csv). Fix: correct the file "
                             "column or add the file.") from None
    except UnicodeDecodeError:
        raise RecordingError(f"{path}: not a text CSV file. Fix: export the recording as CSV "
                             "with a header t_s,v_beam.") from None
    rows = [(i, line) for i, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise RecordingError(f"{path}: empty file (no header, no samples). Fix: write a header "
                             "t_s,v_beam and one row per sample.")
    header = [c.strip() for c in rows[0][1].split(",")]
    if header[:2] != ["t_s", "v_beam"]:
        raise RecordingError(f"{path}: line {rows[0][0]}: header must start with 't_s,v_beam', got "
                             f"{rows[0][1]!r}. Fix: name the columns t_s (s) and v_beam (velocity_units).")
    data = rows[1:]
    if len(data) < 2:
        raise RecordingError(f"{path}: {len(data)} sample(s); a recording needs at least two. Fix: "
                             "export the whole record.")
    fields = [line.split(",") for _, line in data]
    table = pd.DataFrame({"t_s": [f[0] for f in fields], "v_beam": [f[1] if len(f) > 1 else "" for f in fields]})
    lines = [n for n, _ in data]
    cols = []
    for col in ("t_s", "v_beam"):
        x = pd.to_numeric(table[col].str.strip(), errors="coerce").to_numpy(float)
        bad = np.flatnonzero(np.isnan(x) & ~table[col].str.strip().str.lower().isin(["nan", "-nan", "+nan"]))
        if bad.size:
            k = int(bad[0])
            raise RecordingError(f"{path}: line {lines[k]}, column {col}: {table[col].iloc[k]!r} is not a "
                                 f"number ({bad.size} such row(s)). Fix: plain numbers only, e.g. 1.5e-03.")
        nonfinite = np.flatnonzero(~np.isfinite(x))
        if nonfinite.size:
            k = int(nonfinite[0])
            raise RecordingError(f"{path}: line {lines[k]}, column {col}: {table[col].iloc[k].strip()!r} "
                                 f"is not finite ({nonfinite.size} such sample(s)). Fix: remove or repair "
                                 "the dropout; the PSD needs every sample.")
        cols.append(x)
    return cols[0], cols[1], lines


def read_recordings(folder_or_manifest: str | os.PathLike[str]) -> list[Recording]:
    """Read a folder in format granular-wsl-ldv/1 (synthetic or real); velocities in m/s.

    Every cell is checked; sha256 values, when the manifest has them, are verified; the channels
    must share one length and one time axis. Raises :class:`RecordingError`.
    """
    manifest = _manifest_path(folder_or_manifest)
    man = read_manifest(manifest)
    files = recording_files(manifest)[1:]
    out: list[Recording] = []
    seen: dict[int, int] = {}
    axes: list[tuple[Path, np.ndarray]] = []
    for i, (path, row) in enumerate(zip(files, man.to_dict("records")), start=1):
        part = int(_number(manifest, i, "particle", row["particle"], positive=True, integer=True))  # type: ignore[arg-type]
        if part in seen:
            raise RecordingError(f"{manifest}: rows {seen[part]} and {i}: particle {part} listed twice. "
                                 "Fix: one recording per particle.")
        seen[part] = i
        fs = float(_number(manifest, i, "sampling_rate_hz", row["sampling_rate_hz"], positive=True))  # type: ignore[arg-type]
        angle = float(_number(manifest, i, "beam_angle_deg", row["beam_angle_deg"]))  # type: ignore[arg-type]
        if not 0.0 <= angle < 90.0:
            raise RecordingError(f"{manifest}: row {i}, column beam_angle_deg: got {angle!r}; must lie in "
                                 "[0, 90) degrees from the chain axis. Fix: give the beam angle.")
        delay = _number(manifest, i, "trigger_delay_s", row.get("trigger_delay_s"), optional=True)
        n_declared = _number(manifest, i, "n_samples", row.get("n_samples"), integer=True, optional=True)
        units = str(row.get("velocity_units") or "").strip() or "m/s"
        if units not in VELOCITY_UNITS:
            raise RecordingError(f"{manifest}: row {i}, column velocity_units: {units!r} unknown. Fix: use "
                                 f"one of {sorted(VELOCITY_UNITS)}.")
        digest = str(row.get("sha256") or "").strip().lower()
        if digest and path.is_file() and file_sha256(path) != digest:
            raise RecordingError(f"{path}: sha256 {file_sha256(path)} differs from {digest} in "
                                 f"{manifest.name} (row {i}): the file changed after the manifest was "
                                 "written. Fix: restore the file, or write its new sha256 into the manifest.")
        t, vb, lines = _read_channel(path)
        steps = np.diff(t)
        back = np.flatnonzero(steps <= 0)
        if back.size:
            k = int(back[0])
            raise RecordingError(f"{path}: line {lines[k + 1]}: t_s = {float(t[k + 1]):.10g} is not after t_s = "
                                 f"{float(t[k]):.10g} on line {lines[k]}; rows must be in time order. Fix: sort the "
                                 "rows by t_s (or repair the time column).")
        off = np.flatnonzero(~np.isclose(steps, 1.0 / fs, rtol=1e-6, atol=1e-12))
        if off.size:
            k = int(off[0])
            raise RecordingError(f"{path}: line {lines[k + 1]}: time step {steps[k]:.6g} s from line "
                                 f"{lines[k]} differs from 1/sampling_rate_hz = {1.0 / fs:.6g} s "
                                 f"(sampling_rate_hz = {fs!r} in {manifest.name}, row {i}). Fix: give the "
                                 "true sampling rate, or resample the recording to a uniform grid.")
        if n_declared is not None and int(n_declared) != t.size:
            raise RecordingError(f"{path}: {t.size} samples but {manifest.name} row {i} says n_samples = "
                                 f"{int(n_declared)}. Fix: correct n_samples or restore the file.")
        axes.append((path, t))
        out.append(Recording(particle=part, t_s=t, v_beam_m_per_s=vb * VELOCITY_UNITS[units],
                             beam_angle_deg=angle, sampling_rate_hz=fs,
                             trigger_delay_s=float(delay) if delay is not None else float("nan"),
                             source=str(row.get("source") or "real").strip() or "real"))
    _check_axes(axes)
    return out


def _check_axes(axes: list[tuple[Path, np.ndarray]]) -> None:
    """Every channel on the first channel's time axis (same length, same times to 1e-3 of a step)."""
    ref_path, ref = axes[0]
    dt = float(ref[1] - ref[0])
    for path, t in axes[1:]:
        if t.size != ref.size:
            raise RecordingError(f"{path}: {t.size} samples, {ref_path.name} has {ref.size}; the channels "
                                 "of one folder must have the same length (they are stacked sample by "
                                 "sample, never cut). Fix: export every channel over the same time window.")
        shift = float(np.max(np.abs(t - ref)))
        if shift > 1e-3 * dt:
            raise RecordingError(f"{path}: time axis starts at t_s = {float(t[0]):.10g} s, {ref_path.name} at "
                                 f"{float(ref[0]):.10g} s (largest difference {shift:.6g} s = {shift / dt:.3g} samples); "
                                 "the channels must share one time axis after the trigger. Fix: export "
                                 "every channel relative to the same trigger.")
