"""The work-precision study (``results/benchmarks/work_precision.csv``): error against run time
of every integrator on a verification problem, and the tolerance the pipeline uses."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..analysis.errors import peak_frequency_error_hz, rel_velocity_error
from ..integrate.base import Simulation, Solver
from ..integrate.ivp import simulate
from ..integrate.methods import (
    DEFAULT_METHOD,
    FIXED_STEP_METHODS,
    SCIPY_METHODS,
    STIFF_METHOD,
)
from ..integrate.symplectic import simulate_symplectic
from ..physics.excitation import Chirp, Excitation
from ..physics.motion import Model
from .problem import Problem

WP_COLUMNS = ("method", "problem", "rtol", "dt_s", "error_rel_max", "wsl_freq_error_hz", "wall_s", "cpu_s",
              "n_steps", "n_rhs", "reference", "reference_error_bound", "chosen_default", "scene_setting")

#: scene methods that take the compiled DOP853 path's steps (the path on which the default is chosen)
JUDGED_METHODS = (DEFAULT_METHOD, "auto", "DOP853")


def _timed(fn: Callable[[], Simulation], repeats: int) -> tuple[Simulation, float, float]:
    """Run ``fn`` ``repeats`` times: the last result, the median of its own (integrator) wall
    times and the median CPU time of the whole call in this thread (robust on a busy machine)."""
    walls, cpus, sim = [], [], None
    for _ in range(max(1, repeats)):
        c0 = time.thread_time()
        sim = fn()
        cpus.append(time.thread_time() - c0)
        walls.append(sim.wall_time_s)
    return sim, float(np.median(walls)), float(np.median(cpus))  # type: ignore[return-value]


def warm_up(problem: Problem) -> None:
    """Compile (or load from the numba cache) every compiled kernel, so that timings exclude it."""
    chain, exc, model = problem.at(1e-3)
    short = Chirp(amplitude_m=exc.amplitude_m, sweep_s=1e-4, taper_s=0.0)  # the problem's pulse outlasts 0.1 ms
    simulate(chain, short, model, Solver(DEFAULT_METHOD, 1e-6, 1e-6, max_rel_error=None), 1e-4)
    simulate(chain, short, model, Solver(STIFF_METHOD, 1e-6, 1e-6, max_rel_error=None), 2e-6)
    simulate_symplectic(chain, exc, replace(model, damping_tau_s=None), 1e-6, 1e-5, order=4)


@dataclass(frozen=True)
class WorkPrecisionSettings:
    """The numbers of the work-precision study (config ``numerics.work_precision``).

    ``duration_s``: simulated time of the damped and undamped problems, s (the chirp sweeps over
    it); ``scipy_rtols``: SciPy methods and their tolerances ({method: [rtol, ...]}, Python
    right-hand side); ``fast_rtols``: tolerances of the compiled DOP853 path; ``symplectic_dts``:
    fixed steps of the symplectic methods on the undamped problem ({"verlet"|"yoshida4": [dt_s, ...]}, s);
    ``reference_rtol``: rtol = atol of the compiled reference run; ``repeats``: runs per setting
    (the compiled path runs max(repeats, 5)); ``target_error``: relative velocity error the
    pipeline default must meet; ``dt_sample_s``: output sampling step, s; ``long_duration_s``:
    length of the compiled-only "damped_long" problem, s (None: none); ``stiff_rtols``: tolerances
    of the compiled Radau IIA (``radau-numba``) on the damped problem. Tolerances are rtol = atol."""

    duration_s: float
    scipy_rtols: Mapping[str, Sequence[float]]
    fast_rtols: Sequence[float]
    symplectic_dts: Mapping[str, Sequence[float]]
    reference_rtol: float = 1e-13
    repeats: int = 3
    target_error: float = 1e-6
    dt_sample_s: float = 1e-6
    long_duration_s: float | None = None
    stiff_rtols: Sequence[float] = ()

    @classmethod
    def from_config(cls, wp: Mapping[str, Any]) -> WorkPrecisionSettings:
        """Config ``numerics.work_precision`` (scalars as float or int, the tolerance lists in the
        config's order; ``dt_sample_s`` keeps its default)."""
        long_s = wp.get("long_duration_s")
        return cls(duration_s=float(wp["duration_s"]), scipy_rtols=dict(wp["scipy_rtols"]),
                   fast_rtols=tuple(wp["fast_rtols"]), symplectic_dts=dict(wp["symplectic_dt_s"]),
                   reference_rtol=float(wp["reference_rtol"]), repeats=int(wp["repeats"]),
                   target_error=float(wp["target_error"]), long_duration_s=None if long_s is None else float(long_s),
                   stiff_rtols=tuple(float(r) for r in wp.get("stiff_rtols", [])))


def work_precision(problem: Problem, settings: WorkPrecisionSettings, scene_solver: tuple[str, float] | None = None,
                   log: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:
    """Error against run time for every method, one row per (method, setting), on ``problem``
    run for ``settings.duration_s`` (its chirp sweeping over the whole run); the other names
    below are fields of ``settings`` (:class:`WorkPrecisionSettings`).

    Damped problem (the problem's model): SciPy methods of ``scipy_rtols`` ({method: [rtol, ...]}, Python
    right-hand side), the compiled path at ``fast_rtols`` and the compiled Radau IIA
    (``radau-numba``, the stiff path) at ``stiff_rtols``. Undamped problem (the same with
    damping off): the compiled path and the symplectic methods of ``symplectic_dts``
    ({"verlet"|"yoshida4": [dt_s, ...]}). Each problem's reference is the compiled path at
    ``reference_rtol``; its error bound is its difference to the run at 10x that tolerance.
    Every run is as asked (``max_rel_error=None``: no error estimate, no refinement; the study
    measures the error itself). ``error_rel_max`` is :func:`rel_velocity_error`; ``wsl_freq_error_hz`` is
    :func:`peak_frequency_error_hz` (shift of the 8 strongest PSD peaks); ``wall_s`` the median
    of ``repeats`` runs of the integrator's own wall time, ``cpu_s`` the median thread CPU time
    of the whole call (robust on a shared machine). ``chosen_default`` marks the loosest compiled tolerance with error
    <= ``target_error`` (the pipeline default). The error grows with simulated time, so with
    ``long_duration_s`` (the pipeline's longest scene) the compiled path alone also runs on
    that longer problem ("damped_long": the chirp sweeps over the whole longer record) and the
    default is chosen there. ``scene_solver`` = (method, rtol) of the scene the problem comes from:
    ``scene_setting`` marks the rows that run what the scene runs (``_runs_scene``).
    """
    st = settings
    duration_s, scipy_rtols, fast_rtols, symplectic_dts = st.duration_s, st.scipy_rtols, st.fast_rtols, st.symplectic_dts
    reference_rtol, repeats, target_error, dt_sample_s = st.reference_rtol, st.repeats, st.target_error, st.dt_sample_s
    long_duration_s, stiff_rtols = st.long_duration_s, st.stiff_rtols
    rows: list[dict[str, Any]] = []
    warm_up(problem)
    chain, exc, model = problem.at(duration_s)
    undamped = replace(model, damping_tau_s=None)
    problems: list[tuple[str, Model, Excitation, float]] = [("damped", model, exc, duration_s),
                                                           ("undamped", undamped, exc, duration_s)]
    if long_duration_s is not None and isinstance(exc, Chirp):
        problems.append(("damped_long", model, replace(exc, sweep_s=long_duration_s), long_duration_s))
    for problem, mdl, exc, duration_s in problems:
        ref = simulate(chain, exc, mdl, Solver(DEFAULT_METHOD, reference_rtol, reference_rtol, dt_sample_s,
                                               max_rel_error=None), duration_s)
        ref10 = simulate(chain, exc, mdl, Solver(DEFAULT_METHOD, 10 * reference_rtol, 10 * reference_rtol, dt_sample_s,
                                           max_rel_error=None),
                         duration_s)
        bound = rel_velocity_error(ref10.v, ref.v)
        log(f"{problem}: reference {DEFAULT_METHOD} rtol={reference_rtol:g}, error bound {bound:.2e}")

        def add(method: str, rtol: float, dt: float, sim: Simulation, wall: float, cpu: float) -> None:
            rows.append({"method": method, "problem": problem, "rtol": rtol, "dt_s": dt,
                         "error_rel_max": rel_velocity_error(sim.v, ref.v),
                         "wsl_freq_error_hz": peak_frequency_error_hz(sim.t, sim.v, ref.v),
                         "wall_s": wall, "cpu_s": cpu, "n_steps": int(sim.n_steps), "n_rhs": int(sim.n_rhs),
                         "reference": f"{DEFAULT_METHOD} rtol={reference_rtol:g}",
                         "reference_error_bound": bound, "chosen_default": False,
                         "scene_setting": _runs_scene(method, rtol, scene_solver)})
            log(f"  {problem:8s} {method:12s} rtol={rtol:<8.2g} dt={dt:<8.2g} err={rows[-1]['error_rel_max']:.2e} "
                f"wall={wall:.4f}s steps={sim.n_steps}")

        for r in fast_rtols:
            sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(DEFAULT_METHOD, r, r, dt_sample_s,
                                                                             max_rel_error=None),
                                                     duration_s), max(repeats, 5))
            add(DEFAULT_METHOD, r, math.nan, sim, wall, cpu)
        if problem == "damped_long":
            continue
        if problem == "damped":
            for method, rtols in scipy_rtols.items():
                if method not in SCIPY_METHODS:
                    raise ValueError(f"numerics.work_precision.scipy_methods: {method!r} is not one of {SCIPY_METHODS}")
                for r in rtols:
                    sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(method, r, r, dt_sample_s,
                                                                                     max_rel_error=None),
                                                             duration_s), repeats)
                    add(f"scipy.{method}", r, math.nan, sim, wall, cpu)
            for r in stiff_rtols:
                sim, wall, cpu = _timed(lambda: simulate(chain, exc, mdl, Solver(STIFF_METHOD, r, r, dt_sample_s,
                                                                                 max_rel_error=None),
                                                         duration_s), repeats)
                add(STIFF_METHOD, r, math.nan, sim, wall, cpu)
        else:
            for method, dts in symplectic_dts.items():
                if method not in FIXED_STEP_METHODS:
                    raise ValueError(f"numerics.work_precision.symplectic: {method!r} is not one of {FIXED_STEP_METHODS}")
                order = 2 if method == "verlet" else 4
                for dt in dts:
                    sim, wall, cpu = _timed(lambda: simulate_symplectic(chain, exc, mdl, dt, duration_s, dt_sample_s,
                                                                        order), repeats)
                    add(method, math.nan, float(sim.extra["dt_s"]), sim, wall, cpu)
    judge = "damped_long" if any(r["problem"] == "damped_long" for r in rows) else "damped"
    fast_damped = [row for row in rows if row["method"] == DEFAULT_METHOD and row["problem"] == judge
                   and row["error_rel_max"] <= target_error]
    if fast_damped:
        max(fast_damped, key=lambda row: row["rtol"])["chosen_default"] = True
    return rows


def _runs_scene(method: str, rtol: float, scene_solver: tuple[str, float] | None) -> bool:
    if scene_solver is None or not math.isfinite(rtol):
        return False
    name, scene_rtol = scene_solver
    same = method == name or (name in JUDGED_METHODS and method == DEFAULT_METHOD) or method == f"scipy.{name}"
    return bool(same and math.isclose(rtol, scene_rtol, rel_tol=1e-12))


def scene_tolerance_problem(rows: Sequence[dict[str, Any]], scene: str, method: str, rtol: float,
                            target_error: float) -> str | None:
    """Why the scene's own tolerance misses the work-precision target, or None: a scene that takes
    the compiled DOP853 path's steps (:data:`JUDGED_METHODS`) at an rtol looser than the loosest one
    meeting ``target_error`` (``chosen_default``), or when no listed tolerance meets it. Other
    methods are not judged here (the long problem runs the compiled DOP853 only)."""
    if method not in JUDGED_METHODS:
        return None
    where = f"scenes.{scene}.solver.rtol (or solver.rtol)"
    try:
        chosen = default_tolerance(rows)
    except ValueError as err:
        return f"scene {scene!r}: {err}"
    if rtol <= chosen * (1 + 1e-12):
        return None
    judge = [r for r in rows if str(r["chosen_default"]).lower() in ("true", "1")][0]["problem"]
    own = [r for r in rows if r["problem"] == judge and r["method"] == DEFAULT_METHOD
           and math.isclose(float(r["rtol"]), rtol, rel_tol=1e-12)]
    err = f" (error {float(own[0]['error_rel_max']):.3g} on the problem '{judge}')" if own else ""
    return (f"scene {scene!r} runs {method} at rtol = {rtol:g}{err}, looser than {chosen:g}, the loosest tolerance "
            f"whose error on the work-precision problem '{judge}' meets numerics.work_precision.target_error = "
            f"{target_error:g}: the scene's numbers would carry more error than the target. Fix: set {where} to "
            f"{chosen:g} or tighter, or raise numerics.work_precision.target_error.")


def default_tolerance(rows: Sequence[dict[str, Any]]) -> float:
    """The compiled path's rtol marked ``chosen_default`` in a work-precision table."""
    chosen = [float(r["rtol"]) for r in rows if str(r["chosen_default"]).lower() in ("true", "1")]
    if not chosen:
        raise ValueError("work-precision table has no row with chosen_default = True: no compiled "
                         "tolerance met the target error; tighten numerics.work_precision.fast_rtols")
    return chosen[0]

