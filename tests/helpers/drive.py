"""Measurements of a drive signal u0(t) that do not use its formula (for convention tests)."""
from __future__ import annotations

import numpy as np


def zero_crossing_frequency(u: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local frequency 1 / (2 dt) between successive zero crossings of u(t), at their midpoints
    (for a quadratic phase this is the instantaneous frequency at the midpoint, exactly)."""
    i = np.flatnonzero(np.signbit(u[:-1]) != np.signbit(u[1:]))
    tc = t[i] - u[i] * (t[i + 1] - t[i]) / (u[i + 1] - u[i])
    return 0.5 * (tc[1:] + tc[:-1]), 0.5 / np.diff(tc)
