"""File I/O, kept apart from the science: atomic HDF5/CSV writers and readers.

Writers go to a temporary file in the target folder and ``os.replace`` it into place, so an
interrupted job never leaves a half-written file under the final name. HDF5 files carry a
``complete = 1`` attribute written last; readers refuse files without it.

CSV tables say what made them in ``#`` lines above the header (:data:`PROVENANCE_KEYS`, one
``# key: <JSON>`` line each): the package version, the rule and its wildcards, the hash of the
job's parameters, its code fingerprint and the material, F0 and boundary of every chain or scene
among its parameters. A workflow job sets them once (``pipeline.logs.script_logger`` calls
:func:`set_table_provenance`); every table it writes carries them. Read a table with
:func:`read_csv` or ``pandas.read_csv(path, comment="#")``, its provenance with
:func:`read_provenance`.
"""
from __future__ import annotations

import glob
import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence

import numpy as np
import pandas as pd

from ..analysis.spectra import PSD
from ..integrate.base import Simulation

if TYPE_CHECKING:
    import h5py

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    Temp files of ``path`` left by a writer that was killed (SIGKILL: no cleanup ran) are
    removed first; Snakemake's locks guarantee one writer per output at a time."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    for stale in target.parent.glob(glob.escape(f".{target.name}.") + "*.part"):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; give outputs the usual mode
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _attr(v: Any) -> Any:
    if v is None:
        return "none"
    if isinstance(v, (dict, list, tuple)):
        return json.dumps(v, sort_keys=True, default=str)
    return v


def write_h5(path: str | os.PathLike[str], datasets: Mapping[str, np.ndarray],
             attrs: Mapping[str, Any], units: Mapping[str, str] | None = None) -> None:
    """Write datasets + attributes atomically; ``units`` become per-dataset ``units`` attrs."""
    import h5py  # here, not at the top: a job that writes no HDF5 does not pay its import (0.15 s)

    units = units or {}
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", track_order=True) as h:
            for name, data in datasets.items():
                d = h.create_dataset(name, data=np.asarray(data))
                if name in units:
                    d.attrs["units"] = units[name]
            for k, v in attrs.items():
                h.attrs[k] = _attr(v)
            h.attrs["complete"] = 1


def _open_complete(path: str | os.PathLike[str]) -> h5py.File:
    import h5py

    h = h5py.File(path, "r")
    if int(h.attrs.get("complete", 0)) != 1:
        h.close()
        raise OSError(f"{path} is incomplete (no 'complete' attribute): delete it and rerun")
    return h


def read_h5(path: str | os.PathLike[str], names: Sequence[str]) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """({name: dataset}, attributes) of a file written by :func:`write_h5`; refuses incomplete
    files and names the missing dataset."""
    with _open_complete(path) as h:
        missing = [n for n in names if n not in h]
        if missing:
            raise KeyError(f"{path}: no dataset {missing[0]!r} (has {sorted(h)}); rerun the rule that writes it")
        data = {n: h[n][()] for n in names}
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in h.attrs.items()}
    return data, attrs


def write_simulation(path: str | os.PathLike[str], sim: Simulation, attrs: Mapping[str, Any]) -> None:
    """``results/sims/<scene>.h5``: the trajectory, what ran (solver, tolerances, steps, routing) and
    its accuracy record (``Simulation.accuracy``), which :func:`read_simulation` restores; ``attrs``
    add to them (and win where they name the same key)."""
    record = {"routing": sim.routing, **sim.accuracy()}
    meta = {"solver": sim.solver, "rtol": sim.rtol, "atol": sim.atol, "n_steps": sim.n_steps,
            "n_rhs": sim.n_rhs, "wall_time_s": sim.wall_time_s, **sim.extra,
            **{k: v for k, v in record.items() if k not in attrs}, **attrs}
    write_h5(path, {"t": sim.t, "u": sim.u, "v": sim.v, "u0": sim.u0, "f_wall": sim.f_wall}, meta,
             units={"t": "s", "u": "m", "v": "m/s", "u0": "m", "f_wall": "N"})


def read_simulation(path: str | os.PathLike[str]) -> tuple[Simulation, dict[str, Any]]:
    """(Simulation, attributes) from ``results/sims/<scene>.h5``, its routing and accuracy record
    (error estimate, target, refinement, open contacts, requested tolerances) restored."""
    with _open_complete(path) as h:
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in h.attrs.items()}
        target = float(attrs.get("max_rel_error", math.nan))
        sim = Simulation(t=h["t"][()], u=h["u"][()], v=h["v"][()], u0=h["u0"][()],
                         f_wall=h["f_wall"][()], solver=str(attrs["solver"]),
                         rtol=float(attrs["rtol"]), atol=float(attrs["atol"]),
                         n_steps=int(attrs["n_steps"]), n_rhs=int(attrs["n_rhs"]),
                         wall_time_s=float(attrs["wall_time_s"]), routing=str(attrs.get("routing", "")),
                         error_estimate=float(attrs.get("error_estimate", math.nan)),
                         error_method=str(attrs.get("error_method", "")),
                         max_rel_error=None if math.isnan(target) else target,
                         refinement=str(attrs.get("refinement", "")),
                         n_refinements=int(attrs.get("n_refinements", 0)),
                         open_contact_fraction=float(attrs.get("open_contact_fraction", math.nan)),
                         rtol_requested=float(attrs.get("rtol_requested", math.nan)),
                         atol_requested=float(attrs.get("atol_requested", math.nan)))
    return sim, attrs


def write_psd(path: str | os.PathLike[str], psd: PSD, attrs: Mapping[str, Any]) -> None:
    write_h5(path, {"freq_hz": psd.freq_hz, "psd": psd.psd},
             {"resolution_hz": psd.resolution_hz, "window": psd.window, "nperseg": psd.nperseg,
              "t_start_s": psd.t_start_s, **attrs},
             units={"freq_hz": "Hz", "psd": "(m/s)^2/Hz"})


def read_psd(path: str | os.PathLike[str]) -> tuple[PSD, dict[str, Any]]:
    with _open_complete(path) as h:
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in h.attrs.items()}
        psd = PSD(freq_hz=h["freq_hz"][()], psd=h["psd"][()], resolution_hz=float(attrs["resolution_hz"]),
                  window=str(attrs["window"]), nperseg=int(attrs["nperseg"]),
                  t_start_s=float(attrs["t_start_s"]))
    return psd, attrs


#: the provenance lines of a table, in order (see the module docstring)
PROVENANCE_KEYS = ("package_version", "rule", "wildcards", "config_hash", "code_fingerprint", "physics")
_TITLE = "# granular-wsl table; '#' lines: what made it (read the table with pandas.read_csv(path, comment='#'))"
_TABLE_PROVENANCE: dict[str, Any] | None = None


def set_table_provenance(provenance: Mapping[str, Any] | None) -> None:
    """What every table this process writes with :func:`write_csv` records (None: nothing)."""
    global _TABLE_PROVENANCE
    _TABLE_PROVENANCE = None if provenance is None else dict(provenance)


def _provenance_lines(provenance: Mapping[str, Any]) -> str:
    unknown = sorted(set(provenance) - set(PROVENANCE_KEYS))
    if unknown:
        raise ValueError(f"table provenance: unknown keys {unknown}; known: {PROVENANCE_KEYS}")
    lines = [_TITLE] + [f"# {k}: {json.dumps(provenance[k], sort_keys=True, default=str)}"
                        for k in PROVENANCE_KEYS if provenance.get(k) not in (None, {}, [])]
    return "\n".join(lines) + "\n"


def write_csv(path: str | os.PathLike[str], table: pd.DataFrame | Mapping[str, Any],
              provenance: Mapping[str, Any] | None = None) -> None:
    """Tidy CSV, written atomically, floats with 12 significant digits (stable across runs), below
    the ``#`` lines of ``provenance`` (default: what :func:`set_table_provenance` set, if anything)."""
    df = table if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
    prov = _TABLE_PROVENANCE if provenance is None else provenance
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            if prov:
                f.write(_provenance_lines(prov))
            df.to_csv(f, index=False, float_format="%.12g", lineterminator="\n")


def read_csv(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a result table or a ``data_ref`` table ('#' lines: provenance or citation header)."""
    return pd.read_csv(path, comment="#", low_memory=False)  # one dtype per column, read whole


def read_provenance(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The provenance lines of a table written by :func:`write_csv` ({} if it has none)."""
    out: dict[str, Any] = {}
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            key, sep, value = line[1:].strip().partition(": ")
            if sep and key in PROVENANCE_KEYS:
                out[key] = json.loads(value)
    return out


def gather_csv(paths: Sequence[str | os.PathLike[str]]) -> pd.DataFrame:
    """The rows of several tables, one after another, as the text they were written with (every
    cell a string, empty where a table lacks a column; columns in order of first appearance): a
    table gathered from per-scene tables and written with :func:`write_csv` has exactly their rows."""
    frames = [pd.read_csv(p, comment="#", dtype=str, keep_default_na=False) for p in paths]
    if not frames:
        return pd.DataFrame()
    return pd.concat(frames, ignore_index=True, sort=False).fillna("")
