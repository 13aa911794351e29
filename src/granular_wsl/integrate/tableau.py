"""Butcher tableau of DOP853 (SciPy's copy of Hairer's coefficients) as contiguous float64
arrays: the compiled kernel's step, its stability region and its operation counts use it.

The arrays load on first use (PEP 562 module ``__getattr__``): reading SciPy's coefficients
imports ``scipy.integrate`` (about 1 s), which a job running the compiled kernel does not need
(its stages are literals in ``_dop853_stages``).
"""
from functools import cache
from typing import Any

import numpy as np

N_STAGES = 12
N_STAGES_EXTENDED = 16

# name -> attribute of scipy.integrate._ivp.dop853_coefficients; shapes in the comments
_ARRAYS = {
    "TABLEAU_A": "A",  # (16, 16)
    "TABLEAU_B": "B",  # (12,)
    "TABLEAU_C": "C",  # (16,)
    "TABLEAU_E3": "E3",  # (13,)
    "TABLEAU_E5": "E5",  # (13,)
    "TABLEAU_D": "D",  # (4, 16)
}

__all__ = ["N_STAGES", "N_STAGES_EXTENDED", *_ARRAYS]


@cache
def _array(name: str) -> np.ndarray:
    from scipy.integrate._ivp import dop853_coefficients as dop

    return np.ascontiguousarray(getattr(dop, _ARRAYS[name]), dtype=np.float64)


def __getattr__(name: str) -> Any:
    if name in _ARRAYS:
        return _array(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
