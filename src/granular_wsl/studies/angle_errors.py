"""Contact-angle errors of mis-set chains.

Angles are axes crossing angles in (0, 90] (``contact.check_angle``). An error pushing a
90 deg contact past 90 deg gives the crossing angle 180 - alpha: two lines crossing at 91 deg
also cross at 89 deg, so beta(90 + e) = beta(90 - e) (``fold_angle``). Errors larger than the
smallest angle would make it cross 0 (line contact) and are refused.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["fold_angle"]


def fold_angle(alpha_deg: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Crossing angle in (0, 90]: alpha > 90 maps to 180 - alpha (axes are lines, not vectors)."""
    a = np.asarray(alpha_deg, dtype=float)
    a = np.where(a > 90.0, 180.0 - a, a)
    if np.any(~np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f"perturbed contact angle {a.min()!r} deg is not in (0, 90]: the angle error "
                         "exceeds the smallest contact angle; lower sweeps.angle_tolerance.half_widths_deg")
    return a
