"""Power spectral density of the velocity along the chain (paper Sec. IV A, Fig. 3a)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray


@dataclass(frozen=True)
class PSD:
    """One-sided PSD of v at each particle: psd[j, i] in (m/s)^2/Hz at freq_hz[i]."""

    freq_hz: NDArray[np.float64]
    psd: NDArray[np.float64]  # (N, F)
    resolution_hz: float  # bin spacing fs/nperseg: the frequency resolution of the estimate
    window: str
    nperseg: int
    t_start_s: float


def psd_along_chain(t: NDArray[np.float64], v: NDArray[np.float64], *, window: str = "hann",
                    nperseg: int | None = None, t_start_s: float = 0.0,
                    f_max_hz: float | None = None) -> PSD:
    """PSD of each particle's velocity with scipy.signal (periodogram, or Welch if nperseg given).

    The record from ``t_start_s`` on is used. With ``nperseg=None`` the whole record is one
    segment, so the resolution is 1/T_record; Welch trades resolution for variance.
    """
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    if v.ndim != 2 or v.shape[0] != t.size:
        raise ValueError(f"v must have shape (n_t, N) with n_t = len(t) = {t.size}, got {v.shape}")
    dt = float(np.median(np.diff(t)))
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0):
        raise ValueError("psd_along_chain needs a uniform time grid")
    sel = t >= t_start_s - 0.5 * dt
    vv = v[sel]
    if vv.shape[0] < 16:
        raise ValueError(f"psd.t_start_s = {t_start_s!r} leaves {vv.shape[0]} samples; lower it")
    fs = 1.0 / dt
    if nperseg is None or nperseg >= vv.shape[0]:
        n = vv.shape[0]
        f, p = scipy.signal.periodogram(vv, fs=fs, window=window, axis=0, detrend=False)
    else:
        n = int(nperseg)
        f, p = scipy.signal.welch(vv, fs=fs, window=window, nperseg=n, axis=0, detrend=False)
    if f_max_hz is not None:
        keep = f <= f_max_hz
        f, p = f[keep], p[keep]
    return PSD(freq_hz=f, psd=np.ascontiguousarray(p.T), resolution_hz=fs / n, window=window,
               nperseg=n, t_start_s=float(t_start_s))
