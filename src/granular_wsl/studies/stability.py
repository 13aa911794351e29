"""The stability suite (``results/tables/stability.csv``): stiff and extreme variants of a
verification problem, each run through ``integrate.simulate`` with ``method = "auto"`` and
judged against a reference."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Callable, Mapping

import numpy as np

from ..analysis.errors import energy_drift, psd_relative_difference, rel_velocity_error
from ..integrate.base import Simulation, SimulationError, Solver
from ..integrate.ivp import simulate
from ..integrate.methods import DEFAULT_METHOD
from ..integrate.stiffness import stiffness_info
from ..integrate.symplectic import simulate_symplectic
from ..physics.chain import Chain
from ..physics.excitation import Excitation, with_amplitude
from ..physics.motion import Model, contacts_open_fraction
from .problem import Problem
from .work_precision import warm_up

#: stiff cases are judged against SciPy's ``Radau`` with the Python right-hand side
STIFF_REFERENCE_METHOD = "Radau"

STABILITY_COLUMNS = ("case", "description", "method", "routing", "stiffness_ratio", "rtol", "n_steps",
                     "wall_s", "error_metric", "error", "reference", "energy_drift", "contacts_open_fraction",
                     "criterion", "passed", "note")


@dataclass(frozen=True)
class StabilitySettings:
    """The numbers of the stability suite (config ``numerics.stability``), times in s.

    ``duration_s``: simulated time of the non-stiff cases; ``undamped_duration_s`` and
    ``undamped_sweep_s``: length of the undamped energy-drift run and of its chirp (the energy is
    measured after it); ``rtol``: tolerance of the runs under test; ``reference_rtol``: of the
    compiled DOP853 reference runs; ``error_limit``: pass limit of the relative velocity error
    (non-stiff, no gaps); ``psd_limit``: of the chain-summed PSD relative L2 difference where
    contacts open; ``drift_limit``: of the relative energy drift of undamped runs;
    ``stiff_duration_s``, ``stiff_reference_rtol`` and ``stiff_error_limit``: simulated time,
    reference (SciPy Radau) tolerance and error limit of the stiff cases. Tolerances are rtol = atol."""

    duration_s: float = 2e-3
    undamped_duration_s: float = 50e-3
    undamped_sweep_s: float = 5e-3
    rtol: float = 1e-8
    reference_rtol: float = 1e-12
    error_limit: float = 1e-5
    psd_limit: float = 1e-2
    drift_limit: float = 1e-6
    stiff_duration_s: float = 0.5e-3
    stiff_reference_rtol: float = 1e-10
    stiff_error_limit: float = 1e-3

    @classmethod
    def from_config(cls, stability: Mapping[str, Any]) -> StabilitySettings:
        """Config ``numerics.stability`` (but its ``scene``), each number as float; a key the mapping
        lacks keeps the study's default."""
        return cls(**{k: float(v) for k, v in stability.items() if k != "scene"})


def stability_suite(problem: Problem, settings: StabilitySettings = StabilitySettings(),
                    log: Callable[[str], None] = lambda s: None) -> list[dict[str, Any]]:
    """Stiff and extreme variants of ``problem`` (Eq. 4): one row per case; the names below are
    fields of ``settings`` (:class:`StabilitySettings`).

    Every case runs through ``integrate.simulate`` with ``method = "auto"`` at ``rtol`` and is
    compared with a reference (the compiled DOP853 at ``reference_rtol`` unless stated). Where
    contacts open, the right-hand side loses smoothness and point-wise agreement is not
    expected of any method (a gap opening shifted by one step shifts everything after it):
    those cases are judged on the chain-summed PSD (:func:`psd_relative_difference`) and the
    point-wise error is only reported.
    """
    st = settings
    duration_s, undamped_duration_s, undamped_sweep_s = st.duration_s, st.undamped_duration_s, st.undamped_sweep_s
    rtol, reference_rtol, error_limit, psd_limit, drift_limit = (st.rtol, st.reference_rtol, st.error_limit,
                                                                 st.psd_limit, st.drift_limit)
    stiff_duration_s, stiff_reference_rtol, stiff_error_limit = (st.stiff_duration_s, st.stiff_reference_rtol,
                                                                 st.stiff_error_limit)
    rows: list[dict[str, Any]] = []
    base_chain, base_exc, model = problem.at(duration_s)
    auto = Solver("auto", rtol, rtol)
    warm_up(problem)

    def reference(chain: Chain, exc: Excitation, mdl: Model, T: float, r: float = reference_rtol) -> Simulation:
        return simulate(chain, exc, mdl, Solver(DEFAULT_METHOD, r, r, max_rel_error=None), T)  # as asked: the yardstick

    def case(name: str, description: str, chain: Chain, exc: Excitation, mdl: Model, T: float = duration_s,
             gaps: bool = False, energy_from: float | None = None, ref_rtol: float = reference_rtol,
             extra_check: Callable[[Simulation], tuple[bool, str]] | None = None, stiff: bool = False) -> None:
        log(f"case {name}")
        # where contacts open point-wise accuracy is not the criterion (the PSD is): no error target there,
        # the run's estimate is recorded (integrate.accuracy; the re-run at rtol/100 still happens)
        sim = simulate(chain, exc, mdl, replace(auto, max_rel_error=math.inf) if gaps else auto, T)
        reason = sim.routing.removeprefix("auto: ")
        info = stiffness_info(chain, mdl, exc, auto.rtol)
        if stiff:  # stiff: the reference is SciPy's Radau (Python rhs) at a tight tolerance
            ref = simulate(chain, exc, mdl, Solver(STIFF_REFERENCE_METHOD, stiff_reference_rtol, stiff_reference_rtol,
                                                   max_rel_error=None), T)
            ref_name = f"scipy.{STIFF_REFERENCE_METHOD} rtol={stiff_reference_rtol:g}"
            limit = stiff_error_limit
        else:
            ref = reference(chain, exc, mdl, T, ref_rtol)
            ref_name = f"{DEFAULT_METHOD} rtol={ref_rtol:g}"
            limit = error_limit
        err = rel_velocity_error(sim.v, ref.v)
        row: dict[str, Any] = {"case": name, "description": description, "method": sim.solver, "routing": reason,
                               "stiffness_ratio": info.stiffness_ratio, "rtol": sim.rtol, "n_steps": sim.n_steps,
                               "wall_s": sim.wall_time_s, "reference": ref_name,
                               "energy_drift": math.nan, "contacts_open_fraction": contacts_open_fraction(chain, ref.u),
                               "note": f"error estimate {sim.error_estimate:.2g}"}
        ok = True
        if gaps:
            perr = psd_relative_difference(sim.t, sim.v, ref.v)
            row.update(error_metric="psd_rel_l2", error=perr,
                       criterion=f"contacts open: chain-summed PSD rel. L2 difference <= {psd_limit:g} "
                                 f"(point-wise error {err:.2e} reported, not judged)")
            ok = perr <= psd_limit
        else:
            row.update(error_metric="rel_velocity_error", error=err,
                       criterion=f"max|v - v_ref|/max|v_ref| <= {limit:g}"
                                 + (" (stiff: must be routed to the L-stable Radau IIA; loose limit because"
                                    " atol, relative to A omega_max, dominates the small velocities)" if stiff else ""))
            ok = err <= limit
        if energy_from is not None:
            drift = energy_drift(sim, chain, mdl, energy_from)
            row["energy_drift"] = drift
            row["criterion"] += f"; energy drift after the drive <= {drift_limit:g}"
            ok = ok and drift <= drift_limit
        if extra_check is not None:
            ok2, note = extra_check(sim)
            row["note"] = f"{note}; {row['note']}"
            row["criterion"] += "; " + note.split(":")[0]
            ok = ok and ok2
        row["passed"] = bool(ok)
        rows.append(row)

    tau = "off" if model.damping_tau_s is None else f"{model.damping_tau_s * 1e3:g} ms"
    drive = (f"{problem.max_force_N:g} N" if problem.max_force_N is not None else f"{problem.displacement_m:g} m") + \
        f" {base_exc.kind}"
    case("paper", f"control: chain {problem.name}, F0 = {problem.precompression_N:g} N, tau = {tau}, {drive}"
         + _drive_note(problem, duration_s), base_chain, base_exc, model)
    short_chain, short_exc, _ = problem.at(stiff_duration_s)
    short = _drive_note(problem, stiff_duration_s)
    case("tau_1e-8", "stiff damping tau = 1e-8 s (overdamped, |lambda| ~ 1e8/s)" + short, short_chain, short_exc,
         Model("hertz", 1e-8), T=stiff_duration_s, stiff=True)
    case("k_wall_1e12", "stiff wall spring k_e = 1e12 N/m (wall mode ~1.6 MHz)" + short, short_chain.with_(k_wall=1e12),
         short_exc, model, T=stiff_duration_s, stiff=True)
    ang = list(problem.angles_deg)
    ang[1] = 0.5
    case("angle_0.5deg", "contact 2 at 0.5 deg (near line contact: large beta)", problem.chain_with(ang),
         base_exc, model)
    n_contacts = len(problem.angles_deg)
    chain90 = problem.chain_with([90.0] * n_contacts, "all90")
    chain8999 = problem.chain_with([89.99] * n_contacts, "all89.99")
    run90 = reference(chain90, base_exc, model, duration_s)

    def continuity(sim: Simulation) -> tuple[bool, str]:
        d = rel_velocity_error(sim.v, run90.v)
        dbeta = float(abs(chain8999.beta[0] / chain90.beta[0] - 1))
        return d <= 10 * dbeta + 1e-6, (f"continuity at 90 deg: |v(89.99) - v(90)|/max|v| = {d:.2e} <= "
                                       f"10 |beta(89.99)/beta(90) - 1| + 1e-6 = {10 * dbeta + 1e-6:.2e}")

    case("angle_89.99deg", "every contact at 89.99 deg (Eq. 2 near its 0/0 point)", chain8999, base_exc, model,
         extra_check=continuity)
    case("angle_90deg", "every contact at exactly 90 deg (Hertz sphere limit)", chain90, base_exc, model)
    weak = base_chain.with_(precompression_N=1e-3)
    case("F0_1e-3N", "weak precompression F0 = 1e-3 N with the paper's drive amplitude: contacts open",
         weak, base_exc, model, gaps=True)
    big = with_amplitude(base_exc, 1000 * base_exc.amplitude_m)
    case("large_drive", f"drive amplitude x1000 ({big.amplitude_m * 1e6:.2g} um > static overlaps): Hertz contacts "
         "open", base_chain, big,
         model, gaps=True)
    # undamped, 50 ms: chirp over the first part, then free ringing (energy must stay constant)
    und_chain, und_exc, _ = problem.at(undamped_sweep_s)
    case("undamped_50ms", f"no damping, chirp {undamped_sweep_s * 1e3:g} ms then free to "
         f"{undamped_duration_s * 1e3:g} ms: energy drift" + _drive_note(problem, undamped_sweep_s), und_chain,
         und_exc, Model("hertz", None),
         T=undamped_duration_s, energy_from=undamped_sweep_s)
    # the symplectic method on the same undamped run
    log("case undamped_50ms_yoshida4")
    und = Model("hertz", None)
    ys = simulate_symplectic(und_chain, und_exc, und, 0.25e-6, undamped_duration_s, order=4)
    yref = reference(und_chain, und_exc, und, undamped_duration_s)
    drift = energy_drift(ys, und_chain, und, undamped_sweep_s)
    yerr = rel_velocity_error(ys.v, yref.v)
    rows.append({"case": "undamped_50ms_yoshida4", "description": "same run, fixed-step symplectic Yoshida (order 4), "
                 "h = 0.25 us", "method": ys.solver, "routing": "requested (symplectic, undamped)",
                 "stiffness_ratio": math.nan, "rtol": math.nan, "n_steps": ys.n_steps, "wall_s": ys.wall_time_s,
                 "error_metric": "rel_velocity_error", "error": yerr, "reference": f"{DEFAULT_METHOD} rtol={reference_rtol:g}",
                 "energy_drift": drift, "contacts_open_fraction": 0.0,
                 "criterion": f"energy drift after the drive <= {drift_limit:g} (bounded, no secular growth); "
                              f"error <= 1e-3", "passed": bool(drift <= drift_limit and yerr <= 1e-3), "note": ""})
    # a NaN stiffness must be an error, never an open contact
    log("case nan_stiffness")
    beta = base_chain.beta.copy()
    bad = min(4, beta.size - 1)  # contact 5, or the last one of a shorter chain
    beta[bad] = np.nan
    try:
        simulate(base_chain.with_(beta=beta), base_exc, model, auto, duration_s)
        passed, note = False, "no error raised"
    except (ValueError, SimulationError) as err:
        passed, note = f"contact {bad + 1}" in str(err), str(err)[:160]
    rows.append({"case": "nan_stiffness", "description": f"beta of contact {bad + 1} = NaN", "method": "-", "routing": "-",
                 "stiffness_ratio": math.nan, "rtol": rtol, "n_steps": 0, "wall_s": 0.0, "error_metric": "-",
                 "error": math.nan, "reference": "-", "energy_drift": math.nan, "contacts_open_fraction": math.nan,
                 "criterion": "refused with an error naming the contact (never read as an open contact)",
                 "passed": passed, "note": note})
    return rows



def _drive_note(problem: Problem, duration_s: float) -> str:
    """How a case's drive was set, when not by the problem's own rule (``Problem.at``: the scene's
    amplitude in a window too short for its force target); else nothing."""
    rule = problem.amplitude_rule(duration_s)
    return f"; drive: {rule}" if rule.startswith("the scene's own") else ""


def failed_cases(rows: list[dict[str, Any]]) -> list[str]:
    """One sentence per case that failed its criterion: the case, its error and what it had to meet,
    with the settings that move it (the suite fails on any, never passes silently)."""
    out = []
    for r in rows:
        if not r["passed"]:
            out.append(f"stability case {r['case']!r} ({r['description']}) failed: {r['error_metric']} = {r['error']:.3g}, "
                       f"energy drift {r['energy_drift']:.3g}, {r['contacts_open_fraction']:.3g} of contact-samples open; "
                       f"criterion: {r['criterion']}. {r['note']} Fix: tighten numerics.stability.rtol, or the "
                       "limit (numerics.stability.error_limit, stiff_error_limit, psd_limit, drift_limit) if the "
                       "criterion does not apply to this chain.".replace("  ", " "))
    return out
