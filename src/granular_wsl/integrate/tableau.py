"""Butcher tableau of DOP853 (SciPy's copy of Hairer's coefficients) as contiguous float64
arrays: the compiled kernel's step, its stability region and its operation counts use it."""
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

TABLEAU_A = np.ascontiguousarray(_dop.A, dtype=np.float64)  # (16, 16)
TABLEAU_B = np.ascontiguousarray(_dop.B, dtype=np.float64)  # (12,)
TABLEAU_C = np.ascontiguousarray(_dop.C, dtype=np.float64)  # (16,)
TABLEAU_E3 = np.ascontiguousarray(_dop.E3, dtype=np.float64)  # (13,)
TABLEAU_E5 = np.ascontiguousarray(_dop.E5, dtype=np.float64)  # (13,)
TABLEAU_D = np.ascontiguousarray(_dop.D, dtype=np.float64)  # (4, 16)
N_STAGES = 12
N_STAGES_EXTENDED = 16
