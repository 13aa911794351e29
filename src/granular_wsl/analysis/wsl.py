"""Wannier-Stark ladder (WSL) peaks: from the PSD map and from the linear eigenmodes.

A WSL state is a mode localised inside the tilted optical band (paper Sec. IV A). The same
criteria apply to both sources so that their results can be compared one to one:

1. frequency inside the union of the local optical bands, [min f_b, max f_c] over the unit
   cells of Eq. (6);
2. localised: participation number PN = (sum p_j)^2 / sum p_j^2 <= ``max_participation``,
   with p_j the energy weight on particle j (|mode amplitude|^2, or the PSD at the peak);
3. not a boundary mode: its largest weight is not on particle 1 or N.

Labels WSL1, WSL2, ... go by increasing energy centre (nearest the actuator first), the
paper's order. ``peak_particles`` are the particles whose amplitude is at least
``amplitude_fraction`` of the largest (the paper's {2,3} for WSL1, {4,5} for WSL2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray

from ..physics.linear import Eigenmodes
from .spectra import PSD


@dataclass(frozen=True)
class WSLCriteria:
    max_participation: float = 4.0
    amplitude_fraction: float = 0.5
    prominence_decades: float = 0.5  # PSD peaks: prominence of log10(sum_j PSD_j)


@dataclass(frozen=True)
class WSLPeak:
    label: str
    freq_hz: float
    freq_uncertainty_hz: float
    peak_particles: tuple[int, ...]
    participation: float
    centre_particle: float


def localisation(weights: NDArray[np.float64], amplitude_fraction: float) -> tuple[tuple[int, ...], float, float]:
    """(peak particles 1-based, participation number, energy centre) of energy weights p_j >= 0."""
    p = np.asarray(weights, float)
    if np.any(~np.isfinite(p)) or np.any(p < 0):
        raise ValueError("localisation needs finite non-negative weights")
    amp = np.sqrt(p)
    particles = tuple(int(j) + 1 for j in np.flatnonzero(amp >= amplitude_fraction * amp.max()))
    pn = float(p.sum() ** 2 / (p**2).sum())
    centre = float((np.arange(1, p.size + 1) * p).sum() / p.sum())
    return particles, pn, centre


def optical_band(band_edges: dict[str, NDArray[np.float64]]) -> tuple[float, float]:
    """[min f_b, max f_c] over the chain's unit cells (Hz)."""
    cells = band_edges["is_unit_cell"] > 0
    return float(band_edges["f_b_hz"][cells].min()), float(band_edges["f_c_hz"][cells].max())


def _select(cands: list[tuple[float, float, NDArray[np.float64]]], band: tuple[float, float],
            crit: WSLCriteria) -> list[WSLPeak]:
    kept = []
    for f, df, p in cands:
        if not band[0] <= f <= band[1]:
            continue
        parts, pn, centre = localisation(p, crit.amplitude_fraction)
        top = int(np.argmax(p)) + 1
        if pn > crit.max_participation or top in (1, p.size):
            continue
        kept.append((centre, f, df, parts, pn))
    kept.sort()
    return [WSLPeak(f"WSL{i}", f, df, parts, pn, c) for i, (c, f, df, parts, pn) in enumerate(kept, 1)]


def pick_wsl_from_modes(modes: Eigenmodes, band_edges: dict[str, NDArray[np.float64]],
                        crit: WSLCriteria = WSLCriteria()) -> list[WSLPeak]:
    """WSL states among the eigenmodes of Eq. (5)."""
    cands = [(float(modes.freq_hz[i]), float(modes.freq_uncertainty_hz[i]), modes.shapes[:, i] ** 2)
             for i in range(modes.freq_hz.size)]
    return _select(cands, optical_band(band_edges), crit)


def pick_wsl_from_psd(psd: PSD, band_edges: dict[str, NDArray[np.float64]],
                      crit: WSLCriteria = WSLCriteria()) -> list[WSLPeak]:
    """WSL peaks of a PSD map: peaks of the chain-summed PSD, refined by a parabola through
    the three top bins of log PSD; uncertainty half a bin (the refinement does better for an
    isolated peak, so this bound is conservative). The spatial profile at the peak bin gives
    the localisation."""
    total = psd.psd.sum(axis=0)
    if not np.all(np.isfinite(total)):
        raise ValueError("PSD contains non-finite values")
    floor = total[total > 0].min() if np.any(total > 0) else 1.0
    logp = np.log10(np.maximum(total, floor))
    idx, _ = scipy.signal.find_peaks(logp, prominence=crit.prominence_decades)
    df = float(psd.freq_hz[1] - psd.freq_hz[0])
    cands = []
    for i in idx:
        if 0 < i < logp.size - 1:
            a, b, c = logp[i - 1], logp[i], logp[i + 1]
            denom = a - 2 * b + c
            shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        else:
            shift = 0.0
        cands.append((float(psd.freq_hz[i] + shift * df), 0.5 * psd.resolution_hz, psd.psd[:, i]))
    return _select(cands, optical_band(band_edges), crit)
