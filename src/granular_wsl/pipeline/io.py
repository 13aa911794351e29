"""File I/O, kept apart from the science: atomic HDF5/CSV writers and readers.

Writers go to a temporary file in the target folder and ``os.replace`` it into place, so an
interrupted job never leaves a half-written file under the final name. HDF5 files carry a
``complete = 1`` attribute written last; readers refuse files without it.
"""
from __future__ import annotations

import glob
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import h5py
import numpy as np
import pandas as pd

from ..analysis.spectra import PSD
from ..integrate.base import Simulation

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
    meta = {"solver": sim.solver, "rtol": sim.rtol, "atol": sim.atol, "n_steps": sim.n_steps,
            "n_rhs": sim.n_rhs, "wall_time_s": sim.wall_time_s, **sim.extra, **attrs}
    write_h5(path, {"t": sim.t, "u": sim.u, "v": sim.v, "u0": sim.u0, "f_wall": sim.f_wall}, meta,
             units={"t": "s", "u": "m", "v": "m/s", "u0": "m", "f_wall": "N"})


def read_simulation(path: str | os.PathLike[str]) -> tuple[Simulation, dict[str, Any]]:
    """(Simulation, attributes) from ``results/sims/<scene>.h5``."""
    with _open_complete(path) as h:
        attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in h.attrs.items()}
        sim = Simulation(t=h["t"][()], u=h["u"][()], v=h["v"][()], u0=h["u0"][()],
                         f_wall=h["f_wall"][()], solver=str(attrs["solver"]),
                         rtol=float(attrs["rtol"]), atol=float(attrs["atol"]),
                         n_steps=int(attrs["n_steps"]), n_rhs=int(attrs["n_rhs"]),
                         wall_time_s=float(attrs["wall_time_s"]))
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


def write_csv(path: str | os.PathLike[str], table: pd.DataFrame | Mapping[str, Any]) -> None:
    """Tidy CSV, written atomically, floats with 12 significant digits (stable across runs)."""
    df = table if isinstance(table, pd.DataFrame) else pd.DataFrame(table)
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False, float_format="%.12g", lineterminator="\n")


def read_csv(path: str | os.PathLike[str]) -> pd.DataFrame:
    """Read a result table or a ``data_ref`` table ('#' lines are the citation header)."""
    return pd.read_csv(path, comment="#", low_memory=False)  # one dtype per column, read whole
