"""Error measures of the verification studies: the velocity error of every report
(``rel_velocity_error``, defined in ``integrate.base``: the measure of the estimate every run
makes, ``integrate.accuracy``), PSD differences for runs where contacts open, the shift of the
strongest PSD peaks (a solver's contribution to a picked WSL frequency), the energy drift of
undamped runs, and the lookup of a solver's WSL-frequency error in a work-precision table."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import scipy
from numpy.typing import NDArray

from ..integrate.base import Simulation, rel_velocity_error  # the one definition: the error every run estimates
from ..physics.chain import Chain
from ..physics.energy import energy
from ..physics.motion import Model


def chain_psd(t: NDArray[np.float64], v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(freq_hz, PSD summed over particles) of a Hann-windowed periodogram of v, (m/s)^2/Hz."""
    fs = 1.0 / float(t[1] - t[0])
    f, p = scipy.signal.periodogram(v, fs=fs, window="hann", axis=0, detrend=False)
    return f, p.sum(axis=1)


def psd_relative_difference(t: NDArray[np.float64], v: NDArray[np.float64], v_ref: NDArray[np.float64],
                            f_max_hz: float = 40e3) -> float:
    """Relative L2 difference of the chain-summed PSDs below ``f_max_hz`` (averages, for runs
    where gaps open and point-wise agreement is not expected)."""
    f, p = chain_psd(t, v)
    _, q = chain_psd(t, v_ref)
    sel = f <= f_max_hz
    return float(np.linalg.norm(p[sel] - q[sel]) / np.linalg.norm(q[sel]))


def peak_frequencies_hz(t: NDArray[np.float64], v: NDArray[np.float64], n_peaks: int = 8,
                        f_min_hz: float = 3e3, f_max_hz: float = 40e3) -> NDArray[np.float64]:
    """The ``n_peaks`` strongest local maxima of the chain-summed PSD, refined by a parabola
    through log PSD at the three bins around each maximum (sub-bin), Hz, ascending."""
    f, p = chain_psd(t, v)
    lp = np.log(np.maximum(p, np.finfo(float).tiny))
    i = np.arange(1, f.size - 1)
    is_max = (lp[i] > lp[i - 1]) & (lp[i] >= lp[i + 1]) & (f[i] >= f_min_hz) & (f[i] <= f_max_hz)
    idx = i[is_max]
    idx = idx[np.argsort(lp[idx])[::-1][:n_peaks]]
    a, b, c = lp[idx - 1], lp[idx], lp[idx + 1]
    den = a - 2 * b + c
    shift = np.where(den != 0, 0.5 * (a - c) / np.where(den != 0, den, 1.0), 0.0)
    return np.sort(f[idx] + shift * (f[1] - f[0]))


def peak_frequency_error_hz(t: NDArray[np.float64], v: NDArray[np.float64], v_ref: NDArray[np.float64],
                            n_peaks: int = 8) -> float:
    """max |f_k - f_k,ref| over the strongest PSD peaks of the reference (sub-bin estimates), Hz.

    This is the solver's contribution to a picked peak frequency (``wsl_freq_error_hz``)."""
    fr = peak_frequencies_hz(t, v_ref, n_peaks)
    fv = peak_frequencies_hz(t, v, n_peaks=3 * n_peaks)
    if fv.size == 0 or fr.size == 0:
        return math.nan
    return float(np.max(np.min(np.abs(fr[:, None] - fv[None, :]), axis=1)))


def energy_drift(sim: Simulation, chain: Chain, model: Model, t_from_s: float) -> float:
    """max |H(t) - H(t_from)| / H(t_from) over t >= t_from (drive off, damping off)."""
    sel = sim.t >= t_from_s - 1e-12
    H = energy(chain, model, sim.u[sel], sim.v[sel], sim.u0[sel])
    return float(np.max(np.abs(H - H[0])) / H[0])


def solver_error_hz(rows: Sequence[dict[str, Any]], method: str, rtol: float, problem: str | None = None) -> float:
    """Solver contribution to a WSL peak frequency (Hz) for a run with ``method`` at ``rtol``.

    Read from the work-precision table (``wsl_freq_error_hz``, rows as dicts, e.g.
    ``io.read_csv(path).to_dict("records")``): the value at the tightest listed rtol that is
    >= ``rtol`` (conservative: a looser tolerance has the larger error). ``problem`` defaults to
    "damped_long" (40 ms, like the pipeline's chirp scenes) where the table has it for the
    method, else "damped". Method names may carry the ``scipy.`` or ``granular_wsl.fast.``
    prefix of ``Simulation.solver``. Raises ValueError if the table has no row for the method
    or ``rtol`` is looser than every listed one.
    """
    base = method.removeprefix("granular_wsl.fast.").removeprefix("scipy.")
    names = {method, base, f"scipy.{base}"}
    if problem is None:
        problem = "damped_long" if any(r["method"] in names and r["problem"] == "damped_long" for r in rows) else "damped"
    cand = [r for r in rows if r["method"] in names and r["problem"] == problem and float(r["rtol"]) >= rtol * (1 - 1e-9)]
    if not cand:
        have = sorted({(r["method"], float(r["rtol"])) for r in rows if r["problem"] == problem}, key=str)
        raise ValueError(f"solver_error_hz: no work-precision row for method {method!r} with rtol >= {rtol:g}; "
                         f"table has {have}. Fix: add the tolerance to numerics.work_precision")
    return float(min(cand, key=lambda r: float(r["rtol"]))["wsl_freq_error_hz"])

