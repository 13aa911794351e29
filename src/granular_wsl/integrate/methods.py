"""The registry of integration methods: the one place that names them.

Each entry says which module runs the method (loaded when first used, so that importing the
registry costs nothing and a SciPy-only run never loads numba) and what kind of method it is;
:func:`granular_wsl.integrate.simulate` dispatches through it. ``auto`` is not a method of its
own: the front door resolves it by the stiffness test (``integrate.stiffness``).
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Literal

Kind = Literal["explicit", "implicit", "symplectic"]


@dataclass(frozen=True)
class Method:
    """One integration method: its name (``solver.method``), the module whose ``run(chain, exc,
    model, solver, duration_s, **options)`` integrates with it, and its kind."""

    name: str
    module: str  # module of granular_wsl.integrate
    kind: Kind
    compiled: bool
    description: str

    def runner(self):
        """The method's ``run`` function (imports its module on first use)."""
        return importlib.import_module(f"granular_wsl.integrate.{self.module}").run


METHODS: dict[str, Method] = {m.name: m for m in (
    Method("dop853-numba", "dop853", "explicit", True,
           "DOP853 compiled with numba: SciPy's steps, one chain or many in lock step (the default)"),
    Method("radau-numba", "radau", "implicit", True,
           "Radau IIA (order 5) compiled with numba, tridiagonal Newton solves: the stiff path"),
    Method("verlet", "symplectic", "symplectic", True, "Stormer-Verlet, fixed step, undamped runs (order 2)"),
    Method("yoshida4", "symplectic", "symplectic", True, "Yoshida composition of Verlet, fixed step (order 4)"),
    *(Method(name, "scipy_methods", kind, False, f"scipy.integrate.{name} with the Python right-hand side")
      for name, kind in (("RK45", "explicit"), ("DOP853", "explicit"), ("LSODA", "implicit"),
                         ("Radau", "implicit"), ("BDF", "implicit"), ("RK23", "explicit"))),
)}

#: ``solver.method`` values: every registered method and ``auto`` (chosen by the stiffness test)
METHOD_NAMES: tuple[str, ...] = (*METHODS, "auto")
SCIPY_METHODS: tuple[str, ...] = tuple(n for n, m in METHODS.items() if m.module == "scipy_methods")
COMPILED_METHODS: tuple[str, ...] = tuple(n for n, m in METHODS.items() if m.compiled)
#: fixed-step methods: they need ``Solver.fixed_step_s`` and ignore rtol/atol
FIXED_STEP_METHODS: tuple[str, ...] = tuple(n for n, m in METHODS.items() if m.kind == "symplectic")
EXPLICIT_METHODS: tuple[str, ...] = tuple(n for n, m in METHODS.items() if m.kind == "explicit")
#: the method ``auto`` picks for a non-stiff and for a stiff problem
DEFAULT_METHOD = "dop853-numba"
STIFF_METHOD = "radau-numba"


def method(name: str) -> Method:
    """The registered method ``name``; ValueError listing the choices otherwise."""
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"solver.method {name!r} is not a known method; choose one of "
                         f"{', '.join(METHOD_NAMES)}") from None
