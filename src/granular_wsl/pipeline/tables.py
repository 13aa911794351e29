"""Layouts of the result tables that several rules write: package objects in, columns out."""
from __future__ import annotations

import numpy as np

from ..physics.linear import Eigenmodes


def eigenmodes_table(modes: Eigenmodes) -> dict[str, np.ndarray]:
    """Columns of ``results/tables/eigenmodes_<chain>.csv`` and ``results/eigenmodes/<scene>.csv``:
    one row per (mode, particle), modes and particles 1-based, with each mode's frequency, its
    uncertainty and participation number (Eq. 5, 6a/6b)."""
    n = modes.freq_hz.size
    return {
        "mode": np.repeat(np.arange(1, n + 1), n),
        "freq_hz": np.repeat(modes.freq_hz, n),
        "freq_uncertainty_hz": np.repeat(modes.freq_uncertainty_hz, n),
        "participation_number": np.repeat(modes.participation_number, n),
        "particle": np.tile(np.arange(1, n + 1), n),
        "amplitude": modes.shapes.T.ravel(),
    }

