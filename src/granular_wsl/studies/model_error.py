"""The error a simplified model (linear contacts, no damping) makes against Eq. (4) in full."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..analysis.spectra import psd_along_chain
from ..integrate.base import Simulation


def compare_models(simplified: Simulation, full: Simulation, psd: Mapping[str, Any]) -> dict[str, float]:
    """Velocity error max|v_s - v_f| / max|v_f|, and the shift of the strongest PSD peaks.

    The peak shift compares the chain-summed PSD maxima in each of the full model's three
    strongest peaks' neighbourhoods (+-2 resolution bins)."""
    if simplified.v.shape != full.v.shape:
        raise ValueError("simplified and full simulations differ in shape; rerun both")
    err = float(np.max(np.abs(simplified.v - full.v)) / np.max(np.abs(full.v)))
    kw = dict(window=psd["window"], nperseg=psd["nperseg"], t_start_s=float(psd["t_start_s"]),
              f_max_hz=float(psd["f_max_hz"]))
    ps = psd_along_chain(simplified.t, simplified.v, **kw)
    pf = psd_along_chain(full.t, full.v, **kw)
    tf, ts = pf.psd.sum(axis=0), ps.psd.sum(axis=0)
    order = np.argsort(tf)[::-1]
    picked: list[int] = []
    for i in order:
        if all(abs(i - j) > 5 for j in picked):
            picked.append(int(i))
        if len(picked) == 3:
            break
    shifts = []
    for i in picked:
        lo, hi = max(i - 2, 0), min(i + 3, ts.size)
        shifts.append(abs(pf.freq_hz[lo + int(np.argmax(ts[lo:hi]))] - pf.freq_hz[i]))
    return {"velocity_error_rel_max": err,
            "peak_shift_max_hz": float(max(shifts)) if shifts else np.nan,
            "psd_resolution_hz": pf.resolution_hz,
            "max_transmitted_force_simplified_N": float(np.max(np.abs(simplified.f_wall))),
            "max_transmitted_force_full_N": float(np.max(np.abs(full.f_wall)))}
