"""Integrators of Eq. (4) with (6a)/(6b), behind one front door in the manner of SciPy's
``solve_ivp``: :func:`simulate` (one chain) and :func:`simulate_batch` (many chains), dispatching
through the one registry :data:`METHODS` (``integrate.methods``) or ``auto`` (by the stiffness
test, ``integrate.stiffness``). One module per method family: ``scipy_methods``, ``dop853``,
``radau``, ``symplectic``; the compiled families share ``compiled``. Imports ``physics`` only.

The compiled families load numba when first used: ``simulate``, ``simulate_batch`` and
``BatchResult`` are imported from ``integrate.ivp`` on first access, so that a job that only
reads simulations does not pay for the compiler.
"""
from .base import Save, Simulation, SimulationError, Solver, atol_vector, sample_grid
from .methods import (
    COMPILED_METHODS,
    FIXED_STEP_METHODS,
    METHOD_NAMES,
    METHODS,
    SCIPY_METHODS,
    Method,
)

__all__ = ["BatchResult", "COMPILED_METHODS", "FIXED_STEP_METHODS", "METHODS", "METHOD_NAMES", "Method",
           "SCIPY_METHODS", "Save", "SavedBatch", "Simulation", "SimulationError", "Solver", "atol_vector", "choose_method",
           "sample_grid", "simulate", "simulate_batch", "stiffness_info"]

_LAZY = {"simulate": "ivp", "simulate_batch": "ivp", "BatchResult": "dop853", "SavedBatch": "dop853",
         "choose_method": "stiffness",
         "stiffness_info": "stiffness"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
