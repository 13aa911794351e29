"""The verification studies follow the scene they run on: reachable drives on a long chain, the
scene's own tolerance judged against the work-precision target, failed stability cases that
fail the study, and a report caption that names the scene's problem."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import jinja2
import pytest
import yaml

from granular_wsl.physics.excitation import Chirp
from granular_wsl.physics.motion import (
    Model,
    linear_wall_force_per_metre,
    smallest_static_overlap,
    wave_arrival_time_s,
)
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.config import problem_from_config, resolve_scene, validate_config
from granular_wsl.studies import stability
from granular_wsl.studies import work_precision as wpr
from granular_wsl.studies.problem import Problem

ROOT = Path(__file__).resolve().parents[3]
STEEL = Material(7800.0, 2.0e11, 0.30, 9.5e-3, 1.0e-2)


def _long_steel(n_particles: int = 120) -> Problem:
    """A user's scene: 0.55 N at the wall of a 120-particle steel chain, 4 ms chirp in an 8 ms record."""
    return Problem(name="long", angles_deg=tuple(([90.0, 40.0] * n_particles)[: n_particles - 1]), material=STEEL,
                   precompression_N=50.0, boundary=Boundary(4.2e7, 1.5e8), eccentricity="approx",
                   model=Model("hertz", 12.5e-3), shape=Chirp(1.0, 5e3, 3e4, sweep_s=4e-3), max_force_N=0.55,
                   record_s=8e-3, scene="long_chirp")


def test_short_cases_on_a_long_chain_run_the_scenes_own_drive():
    # the stability suite's 0.5 ms stiff cases: the wave cannot reach the wall of 120 particles in
    # 0.5 ms, so a force target would ask for an unbounded drive; the case runs the scene's own amplitude
    pr = _long_steel()
    assert wave_arrival_time_s(pr.chain_with(), pr.shape) > 0.5e-3
    chain, exc, _ = pr.at(0.5e-3)
    assert exc.amplitude_m == pytest.approx(pr.scene_amplitude_m(), rel=1e-12)
    assert exc.amplitude_m < 0.1 * smallest_static_overlap(chain)
    assert "too short for the wave to reach the wall" in pr.amplitude_rule(0.5e-3)
    # a window the wave crosses keeps the force target over that window
    chain, exc, _ = pr.at(8e-3, 4e-3)
    assert exc.amplitude_m == pytest.approx(0.55 / linear_wall_force_per_metre(chain, exc, pr.model, 4e-3), rel=1e-12)


def test_the_papers_cases_are_unchanged():
    # on the paper's chain the wave crosses 0.5 ms: the amplitude is the force target over the
    # window, as before (the numbers of stability.csv and work_precision.csv do not move)
    pr = problem_from_config(ROOT / "config.yaml", "chirp")
    chain, exc, model = pr.at(0.5e-3)
    shape = Chirp(1.0, 5e3, 3e4, sweep_s=0.5e-3)
    assert exc.amplitude_m == 0.55 / linear_wall_force_per_metre(chain, shape, model, 0.5e-3)
    assert pr.amplitude_rule(0.5e-3) == "0.55 N at the wall over the run"


def _rows(errors: dict[float, float], problem: str = "damped_long") -> list[dict]:
    rows = [{"method": wpr.DEFAULT_METHOD, "problem": problem, "rtol": r, "error_rel_max": e,
             "chosen_default": False} for r, e in errors.items()]
    ok = [row for row in rows if row["error_rel_max"] <= 1e-6]
    if ok:
        max(ok, key=lambda row: row["rtol"])["chosen_default"] = True
    return rows


def test_a_scene_looser_than_the_chosen_tolerance_is_named_with_the_fix():
    # the user scene: 40 ms, rtol 1e-8 gives 1.77e-6 > the 1e-6 target, 1e-9 meets it
    rows = _rows({1e-7: 2e-5, 1e-8: 1.77e-6, 1e-9: 7e-8})
    msg = wpr.scene_tolerance_problem(rows, "user", "dop853-numba", 1e-8, 1e-6)
    assert "scene 'user' runs dop853-numba at rtol = 1e-08 (error 1.77e-06 on the problem 'damped_long')" in msg
    assert "Fix: set scenes.user.solver.rtol (or solver.rtol) to 1e-09 or tighter" in msg
    assert wpr.scene_tolerance_problem(rows, "user", "auto", 1e-9, 1e-6) is None
    assert wpr.scene_tolerance_problem(rows, "user", "radau-numba", 1e-4, 1e-6) is None  # not judged here
    none = wpr.scene_tolerance_problem(_rows({1e-7: 2e-5}), "user", "DOP853", 1e-9, 1e-6)
    assert "no compiled tolerance met the target error" in none


def test_work_precision_marks_what_the_scene_runs():
    pr = problem_from_config(ROOT / "config.yaml", "chirp")
    settings = wpr.WorkPrecisionSettings(5e-4, scipy_rtols={"DOP853": [1e-8]}, fast_rtols=[1e-6, 1e-8],
                                         symplectic_dts={}, repeats=3)
    rows = wpr.work_precision(pr, settings, scene_solver=("dop853-numba", 1e-8))
    marked = {(r["method"], r["problem"], r["rtol"]) for r in rows if r["scene_setting"]}
    assert marked == {("dop853-numba", "damped", 1e-8), ("dop853-numba", "undamped", 1e-8)}


def test_a_failed_stability_case_is_a_failure_with_its_criterion():
    rows = [{"case": "undamped_50ms", "description": "no damping", "passed": False, "error_metric": "rel_velocity_error",
             "error": 3e-5, "energy_drift": 2e-6, "contacts_open_fraction": 0.0,
             "criterion": "max|v - v_ref|/max|v_ref| <= 1e-05; energy drift after the drive <= 1e-06", "note": ""},
            {"case": "paper", "description": "control", "passed": True}]
    (msg,) = stability.failed_cases(rows)
    assert "stability case 'undamped_50ms' (no damping) failed: rel_velocity_error = 3e-05" in msg
    assert "energy drift 2e-06" in msg and "Fix: tighten numerics.stability.rtol" in msg


@pytest.mark.parametrize("scene", ["chirp", "pulse_wsl1"])
def test_report_caption_names_the_scenes_problem(scene):
    with open(ROOT / "config.yaml") as f:
        cfg = validate_config(yaml.safe_load(f), ROOT / "workflow" / "schemas" / "config.schema.yaml")
    cfg["chains"]["long"] = {"angles_deg": [90.0, 40.0] * 30}
    sc = {**resolve_scene(cfg, scene), "chain": "long", "precompression_N": 50.0}
    snk = SimpleNamespace(params=SimpleNamespace(scene=sc, wp=cfg["numerics"]["work_precision"]))
    env = jinja2.Environment(trim_blocks=True, lstrip_blocks=True, undefined=jinja2.StrictUndefined)
    text = env.from_string((ROOT / "workflow" / "report" / "work_precision.rst").read_text()).render(snakemake=snk)
    assert f"scene ``{scene}``: chain\n``long``, F0 = 50.0 N" in text
    assert "Paper chain" not in text
    assert ("a 5000.0-30000.0 Hz chirp" in text) == (scene == "chirp")
    assert ("a GMSP at WSL1 (FWHM 0.00082 s)" in text) == (scene == "pulse_wsl1")
    assert "``dop853-numba`` at rtol = 1e-08" in text
