"""Catalogue of bad inputs: each is refused before any job runs, with a message that names the
key, the value and the fix, and leaves no output behind.

Every case is checked at unit level (granular_wsl.pipeline.config, milliseconds each), and as
config.yaml of a private copy of the workflow through both the config command line and
`snakemake -n` (the same refusal); a handful go end to end through the Snakemake CLI, both as a
dry run (`snakemake -n`) and as a real run (`snakemake --cores 1`).
"""
from __future__ import annotations

import copy
import itertools
import re
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml
from wfcopy import (
    SCHEMA,
    TINY_TARGETS,
    result_files,
    snakemake,
    snakemake_many,
    tiny_config,
    workflow_copy,
)

from granular_wsl.pipeline.config import (
    ConfigError,
    check_yaml_file,
    unknown_target_problems,
    validate_config,
)

DELETE = object()


def setting(path: str, value: Any) -> Callable[[dict[str, Any]], None]:
    """Mutation: set (or with DELETE remove) the dotted ``path`` of a config."""
    keys = path.split(".")

    def mutate(cfg: dict[str, Any]) -> None:
        node = cfg
        for k in keys[:-1]:
            node = node[k]
        if value is DELETE:
            del node[keys[-1]]
        else:
            node[keys[-1]] = copy.deepcopy(value)

    return mutate


def both(*mutations: Callable[[dict[str, Any]], None]) -> Callable[[dict[str, Any]], None]:
    """Mutation: several mutations in turn."""
    def mutate(cfg: dict[str, Any]) -> None:
        for m in mutations:
            m(cfg)

    return mutate


# id, mutation, then three texts the message must contain: the key, the value, the fix.
CASES: list[tuple[str, Callable[[dict[str, Any]], None], str, str, str]] = [
    ("density_negative", setting("material.density", -1.0), "material.density", "-1.0", "must be > 0"),
    ("youngs_modulus_72e9_string", setting("material.youngs_modulus", "72e9"),
     "material.youngs_modulus", "'72e9'", "write 7.2e+10"),
    ("poisson_ratio_0.5", setting("material.poisson_ratio", 0.5), "material.poisson_ratio", "0.5", "must be < 0.5"),
    ("poisson_ratio_-1.5", setting("material.poisson_ratio", -1.5), "material.poisson_ratio", "-1.5", "must be > -1"),
    ("radius_zero", setting("material.radius", 0.0), "material.radius", "got 0.0", "must be > 0"),
    ("height_negative", setting("material.height", -0.018), "material.height", "-0.018", "must be > 0"),
    ("material_key_missing", setting("material.radius", DELETE), "material.radius", "missing", "Fix: add it. R in m"),
    ("scene_chain_missing", setting("scenes.tiny_chirp.chain", DELETE), "scenes.tiny_chirp.chain", "missing",
     "Fix: add it. Name of a chain"),
    ("F0_zero", setting("precompression_N", 0.0), "precompression_N", "got 0.0", "must be > 0"),
    ("tau_negative", setting("damping_tau_s", -1.0e-3), "damping_tau_s", "-0.001", "must be > 0"),
    ("angle_zero", setting("chains.tiny.angles_deg", [90.0, 0.0, 90.0, 40.0]),
     "chains.tiny.angles_deg[1]", "got 0.0", "must be >= 0.001"),
    ("angle_above_90", setting("chains.tiny.angles_deg", [90.0, 95.0, 90.0, 40.0]),
     "chains.tiny.angles_deg[1]", "got 95.0", "must be <= 90"),
    ("angle_count_too_few", setting("chains.tiny.n_particles", 6),
     "chains.tiny.angles_deg", "4 angles for n_particles = 6", "Fix: give 5 angles or set n_particles: 5"),
    ("angle_count_too_many", setting("chains.tiny.n_particles", 4),
     "chains.tiny.angles_deg", "4 angles for n_particles = 4", "Fix: give 3 angles or set n_particles: 5"),
    ("n_particles_text", setting("chains.tiny.n_particles", "five"),
     "chains.tiny.n_particles", "'five'", "write a whole number"),
    ("chains_as_list", setting("chains", [[90.0, 40.0]]), "chains: got", "[[90.0, 40.0]]", "write a mapping"),
    ("unknown_chain_in_scene", setting("scenes.tiny_chirp.chain", "tinny"),
     "scenes.tiny_chirp.chain", "'tinny'", "'tiny']. Fix: use one of them"),
    ("unknown_top_level_key", setting("solvr", {"rtol": 1.0e-6}), "(top level)", "'solvr'", "correct the spelling"),
    ("unknown_material_key", setting("material.densty", 2187.0), "in material", "'densty'", "correct the spelling"),
    ("unknown_scene_key", setting("scenes.tiny_chirp.durations", 0.003),
     "in scenes.tiny_chirp", "'durations'", "correct the spelling"),
    ("unknown_excitation_key", setting("scenes.tiny_pulse.excitation.f_centre_hz", 1.4e4),
     "in scenes.tiny_pulse.excitation", "'f_centre_hz'", "correct the spelling"),
    ("unknown_scene_psd_override_key", setting("scenes.tiny_chirp.psd", {"f_maxhz": 1.0e4}),
     "in scenes.tiny_chirp.psd", "'f_maxhz'", "'f_max_hz'"),
    ("no_scenes", setting("scenes", {}), "scenes", "got {}", "add at least 1 entry"),
    ("unknown_product", setting("scenes.tiny_chirp.products", ["psd", "wsl"]),
     "scenes.tiny_chirp.products[1]", "'wsl'", "'wsl_peaks'"),
    ("unknown_excitation_kind", setting("scenes.tiny_chirp.excitation.kind", "sine"),
     "scenes.tiny_chirp.excitation.kind", "'sine'", "allowed values: ['chirp', 'gmsp', 'impact']"),
    ("wsl_peaks_on_gmsp_scene", setting("scenes.tiny_pulse.products", ["spacetime", "wsl_peaks"]),
     "scenes.tiny_pulse.products", "'gmsp'", "Fix: drop 'wsl_peaks' or use a chirp excitation"),
    ("gmsp_without_f_center", setting("scenes.tiny_pulse.excitation.f_center_hz", DELETE),
     "scenes.tiny_pulse.excitation.f_center_hz", "'gmsp'", "Fix: add e.g. f_center_hz: WSL1"),
    ("bad_wsl_label", setting("scenes.tiny_pulse.excitation.f_center_hz", "WSLx"),
     "scenes.tiny_pulse.excitation.f_center_hz", "'WSLx'", "'WSL1'"),
    ("negative_f_center", setting("scenes.tiny_pulse.excitation.f_center_hz", -5.0e3),
     "scenes.tiny_pulse.excitation.f_center_hz", "-5000.0", "positive frequency"),
    ("duration_shorter_than_sweep", setting("scenes.tiny_chirp.duration_s", 0.001),
     "scenes.tiny_chirp.duration_s", "0.001", "make duration_s >= sweep_s"),
    ("duration_with_unit_text", setting("scenes.tiny_chirp.duration_s", "3 ms"),
     "scenes.tiny_chirp.duration_s", "'3 ms'", "plain number in SI units"),
    ("two_amplitudes", setting("scenes.tiny_chirp.excitation.amplitude",
                               {"displacement_m": 1.0e-9, "max_force_N": 0.5}),
     "scenes.tiny_chirp.excitation.amplitude", "'max_force_N': 0.5", "Exactly one of"),
    ("unknown_solver_method", setting("solver.method", "Euler"), "solver.method", "'Euler'", "'DOP853'"),
    ("rtol_too_large", setting("solver.rtol", 0.5), "solver.rtol", "0.5", "must be <= 0.1"),
    ("scene_solver_override_zero_rtol", setting("scenes.tiny_chirp.solver", {"rtol": 0.0}),
     "scenes.tiny_chirp.solver.rtol", "got 0.0", "must be > 0"),
    ("symplectic_without_step", both(setting("scenes.tiny_chirp.solver", {"method": "yoshida4"}),
                                     setting("scenes.tiny_chirp.model", {"damping": False})),
     "scenes.tiny_chirp.solver.method", "'yoshida4'", "add e.g. fixed_step_s: 2.5e-07"),
    ("symplectic_on_damped_scene", setting("scenes.tiny_chirp.solver", {"method": "verlet", "fixed_step_s": 2.5e-7}),
     "scenes.tiny_chirp.solver.method", "'verlet'", "model.damping: false"),
    ("boolean_as_text_from_cli", setting("sweeps", {"full_size": "true"}), "sweeps.full_size", "'true'",
     "--configfile overlay"),
    ("fixed_step_negative", setting("solver.fixed_step_s", -1.0e-7), "solver.fixed_step_s", "-1e-07", "must be > 0"),
    ("scene_name_with_paren", lambda cfg: cfg["scenes"].__setitem__("x(1", cfg["scenes"].pop("tiny_pulse")),
     "scenes.x(1", "'x(1'", "Fix: rename it, e.g. 'x_1'"),
    ("recordings_key_typo", setting("experiment", {"recordings": {"tiny_chrip": "lab"}}),
     "experiment.recordings.tiny_chrip", "'tiny_chrip'", "Fix: key the folder by the scene"),
    ("gmsp_label_not_in_eigenmodes", setting("scenes.tiny_pulse.excitation.f_center_hz", "WSL7"),
     "scenes.tiny_pulse.excitation.f_center_hz", "'WSL7'", "Fix: use one of ['WSL1']"),
    ("psd_start_after_duration", setting("scenes.tiny_chirp.psd", {"t_start_s": 0.01}),
     "scenes.tiny_chirp.psd.t_start_s", "0.01", "Allowed: 0 <= t_start_s < 0.003"),
    ("one_angle", setting("chains.tiny", {"angles_deg": [40.0]}),
     "chains.tiny.angles_deg", "got [40.0] (1 item)", "needs at least 2 items. Fix: give at least 2 items"),
    # --- checks that lived in .smk files (Snakemake refused them, the config command line did not)
    ("sweeps_chain_unknown", setting("sweeps.chain", "papr"), "sweeps.chain", "'papr'", "Fix: use one of"),
    ("mc_batch_size_zero", setting("sweeps.angle_tolerance.default.batch_size", 0),
     "sweeps.angle_tolerance.default.batch_size", "got 0", "must be >= 1"),
    ("mc_solver_not_batchable", setting("sweeps.angle_tolerance.solver.method", "RK45"),
     "sweeps.angle_tolerance.solver.method", "'RK45'", "Fix: use one of those"),
    ("calibration_half_width_not_swept", setting("calibration.angle_half_width_deg", 0.7),
     "calibration.angle_half_width_deg", "got 0.7", "Fix: add it there"),
    ("claims_scene_unknown", setting("claims.scene", "chrip"), "claims.scene", "'chrip'", "Fix: use one of"),
    ("sensitivity_chain_unknown", setting("sensitivity.chains", {"papr": {"bo_scene": None}}),
     "sensitivity.chains.papr", "not a configured chain", "Fix: use one of"),
    ("bo_scene_not_gmsp", setting("sensitivity.chains", {"paper": {"bo_scene": "chirp"}}),
     "sensitivity.chains.paper.bo_scene", "'chirp'", "must be a GMSP scene"),
    ("budget_scene_not_gmsp", setting("sensitivity.budgets", {"chirp": {"targets": {"bo_period_s": {"relative": 0.05}}}}),
     "sensitivity.budgets.chirp", "not a GMSP scene", "Fix: use one of"),
    ("robust_family_not_searched", setting("sensitivity.robust_design.families", ["linear_r03"]),
     "sensitivity.robust_design.families", "'linear_r03'", "Fix: use one of"),
    ("robust_seeds_equal", setting("sensitivity.robust_design.screen_seed", 15),
     "sensitivity.robust_design", "both 15", "give them different values"),
    ("recordings_folder_without_manifest", both(setting("scenes.tiny_chirp.products", ["psd", "wsl_peaks", "experiment"]),
                                                setting("experiment", {"recordings": {"tiny_chirp": "/nonexistent/lab"}})),
     "experiment.recordings.tiny_chirp", "/nonexistent/lab/manifest.csv", "Fix: correct the folder"),
    # --- a drive is reachable or refused (issue 21, group 2)
    ("force_target_unreachable_196_particles", both(
        setting("chains.long", {"angles_deg": [90.0, 40.0] * 97 + [90.0]}),
        setting("scenes.tiny_chirp.chain", "long"),
        setting("scenes.tiny_chirp.excitation.amplitude", {"max_force_N": 0.55})),
     "scenes.tiny_chirp.excitation.amplitude.max_force_N", "the record is 0.003 s and the wave needs at least",
     "Fix: a duration_s of at least"),
    ("drive_past_the_static_overlap", setting("scenes.tiny_pulse.excitation.amplitude", {"displacement_m": 1.0e-6}),
     "scenes.tiny_pulse.excitation.amplitude", "1e-06 m", "strongly_nonlinear: true"),
    # --- the validity domain (groups 3 and 7)
    ("static_overlap_beyond_hertz", setting("scenes.tiny_chirp.precompression_N", 1.0e4),
     "scenes.tiny_chirp (chain 'tiny'", "static overlap at F0 = 10000 N", "lower precompression_N to <="),
    ("angle_below_the_ellipse_bound", setting("chains.tiny.angles_deg", [90.0, 0.5, 90.0, 40.0]),
     "chains.tiny: contact 2 at 0.5 deg", "longer than the cylinder height", "raise the angle to >= 1.49 deg"),
    ("sampling_below_nyquist", setting("scenes.tiny_chirp.solver.dt_sample_s", 1.0e-4),
     "scenes.tiny_chirp.solver.dt_sample_s = 0.0001", "Nyquist frequency 5000 Hz", "Fix: dt_sample_s <="),
    ("psd_range_below_the_band", setting("scenes.tiny_chirp.psd", {"f_max_hz": 1.0e4}),
     "scenes.tiny_chirp.psd.f_max_hz = 10000", "reaches 30000 Hz", "Fix: f_max_hz >= 30000"),
    ("pulse_longer_than_the_record", setting("scenes.tiny_pulse.excitation.fwhm_s", 1.0e-2),
     "scenes.tiny_pulse.excitation", "fwhm_s = 0.01", "Fix: make duration_s >="),
    ("taper_over_half_the_sweep", setting("scenes.tiny_chirp.excitation.taper_s", 1.5e-3),
     "scenes.tiny_chirp.excitation.taper_s = 0.0015", "sweep_s = 0.002", "shorten taper_s or lengthen sweep_s"),
    ("duration_in_ms_typed_as_s", setting("scenes.chirp.duration_s", 40.0),
     "scenes.chirp.duration_s = 40 s", "GB", "duration_s is in seconds: 0.04 for 40 ms"),
    ("chirp_key_on_a_gmsp_scene", setting("scenes.tiny_pulse.excitation.sweep_s", 0.002),
     "in scenes.tiny_pulse.excitation", "'sweep_s'", "correct the spelling or remove the key"),
    ("gmsp_key_on_a_chirp_scene", setting("scenes.tiny_chirp.excitation.fwhm_s", 8.2e-4),
     "in scenes.tiny_chirp.excitation", "'fwhm_s'", "correct the spelling or remove the key"),
    ("figures_psd_scene_typo", setting("figures.psd_scene", "chrip"), "figures.psd_scene", "'chrip'",
     "Fix: name one of them"),
    ("figures_chain_typo", setting("figures.chain", "papr"), "figures.chain", "'papr'", "Fix: name one of them"),
    ("figures_spacetime_scene_typo", setting("figures.spacetime", [{"scene": "pulse_wsl3", "label": "WSL1"}]),
     "figures.spacetime[0].scene", "'pulse_wsl3'", "Fix: name one of them"),
    ("noise_sweep_scene_without_wsl_peaks", setting("experiment.noise_sweep", {"scene": "pulse_wsl1"}),
     "experiment.noise_sweep.scene", "'pulse_wsl1'", "Fix: name one of them"),
    ("stiff_wall_with_an_explicit_method", both(setting("scenes.tiny_chirp.boundary", {"k_wall_N_per_m": 1.0e12}),
                                                setting("scenes.tiny_chirp.solver.method", "dop853-numba")),
     "scenes.tiny_chirp.solver.method", "'dop853-numba' is explicit but the problem is stiff", "'radau-numba'"),
]

#: the memory the catalogue's checks compare with (16 GB: the ~14 GB of `duration_s: 40` on the
#: paper's chain is refused on any machine the catalogue runs on)
MEMORY_BYTES = "16e9"


@pytest.fixture(autouse=True)
def _memory(monkeypatch):
    monkeypatch.setenv("GRANULAR_WSL_MEMORY_BYTES", MEMORY_BYTES)


def _message(mutate: Callable[[dict[str, Any]], None]) -> str:
    cfg = tiny_config()
    mutate(cfg)
    with pytest.raises(ConfigError) as err:
        validate_config(cfg, SCHEMA)
    return str(err.value)


def test_catalogue_is_large_enough_and_base_is_valid():
    assert len(CASES) >= 15 and len({c[0] for c in CASES}) == len(CASES)
    validate_config(tiny_config(), SCHEMA)  # every failure below comes from its one mutation


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_message(case):
    _, mutate, key, value, fix = case
    msg = _message(mutate)
    assert "(1 problem)" in msg, msg  # the injected problem and nothing else
    for part in (key, value, fix):
        assert part in msg, f"{part!r} missing from:\n{msg}"


def test_solver_enum_matches_the_package():
    """The schema's solver.method enum lists exactly the methods the package integrates."""
    from granular_wsl.integrate import METHOD_NAMES
    from granular_wsl.pipeline.config import load_schema

    enum = load_schema(SCHEMA)["properties"]["solver"]["properties"]["method"]["enum"]
    assert sorted(enum) == sorted(METHOD_NAMES)


MALFORMED = {
    "tab_indent": ("material:\n\tdensity: 2187.0\n", "line 2, column 1"),
    "unclosed_bracket": ("material: {density: 2187.0\nchains: [\n", "line 2, column 7"),
    "missing_space_after_colon": ("material:\n  density: 1\n  radius:[1\n", "line 4, column 1"),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_yaml_names_line_and_column(tmp_path, name):
    text, where = MALFORMED[name]
    path = tmp_path / "config.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        check_yaml_file(path)
    msg = str(err.value)
    assert str(path) in msg and where in msg and "Fix:" in msg, msg


def test_unknown_targets_named():
    cfg = tiny_config()
    probs = unknown_target_problems(
        ["results/sims/chirp.h5", "results/wsl/psd_tiny_chrip.csv", "results/tables/eigenmodes_papr.csv",
         "results/sims/tiny_chirp.h5", "results/chains/tiny.csv", "all", "--cores"], cfg)
    assert len(probs) == 2, probs
    assert "results/wsl/psd_tiny_chrip.csv" in probs[0] and "'tiny_chrip'" in probs[0] and "'tiny_chirp'" in probs[0]
    assert "Fix:" in probs[0] and "'papr'" in probs[1] and "'tiny'" in probs[1]


# ------------------------------------------------------------------ end to end (Snakemake CLI)
def _overlay(text: str) -> tuple[dict[str, Any] | str | None, list[str], str]:
    return None, ["--configfile", "overlay.yaml"], text


def _replaced(cfg_or_text: dict[str, Any] | str) -> tuple[dict[str, Any] | str | None, list[str], str]:
    return cfg_or_text, [], ""


def _mutated(mutate: Callable[[dict[str, Any]], None]) -> dict[str, Any]:
    cfg = tiny_config()
    mutate(cfg)
    return cfg


# id: (config.yaml or None for the tiny one, extra CLI args, overlay text), texts in stderr
CLI_CASES: dict[str, tuple[tuple[Any, list[str], str], list[str]]] = {
    "72e9_in_overlay": (_overlay("material:\n  youngs_modulus: 72e9\n"),
                        ["material.youngs_modulus", "'72e9'", "7.2e+10"]),
    "angle_count_in_overlay": (_overlay("chains:\n  tiny:\n    n_particles: 6\n"),
                               ["chains.tiny.angles_deg", "n_particles = 6", "Fix: give 5 angles"]),
    "wsl_peaks_on_gmsp_scene": (_replaced(_mutated(setting("scenes.tiny_pulse.products", ["wsl_peaks"]))),
                                ["scenes.tiny_pulse.products", "'gmsp'", "Fix: drop 'wsl_peaks'"]),
    "malformed_config_yaml": (_replaced("material:\n\tdensity: 2187.0\n"),
                              ["config.yaml is not valid YAML at line 2, column 1", "Fix:"]),
    "unknown_scene_target": ((None, ["results/sims/tiny_chrip.h5"], ""),
                             ["target results/sims/tiny_chrip.h5", "'tiny_chrip'", "'tiny_chirp'", "Fix:"]),
    # Snakemake parses --configfile itself before the workflow runs: its message names no line.
    "malformed_overlay_yaml": (_overlay("material: {density: 2187.0\n"), ["not valid JSON or YAML"]),
}


#: CLI cases the config command line cannot refuse as Snakemake does: targets (it takes none), and a
#: malformed overlay (Snakemake reads it before the workflow runs; the command line names line and column)
NOT_THE_GATE = {"unknown_scene_target", "malformed_overlay_yaml"}


def _refusal(text: str) -> str:
    """The gate's refusal in a run's output: from the first 'granular-wsl: ' line that is not a
    note about an overlay redefining a scene, through the lines that continue it."""
    lines = text.splitlines()
    start = next((i for i, line in enumerate(lines)
                  if line.startswith("granular-wsl: ") and not re.match(r"granular-wsl: \S+ redefines scene '", line)),
                 None)
    if start is None:
        return ""
    rest = itertools.takewhile(lambda line: line.startswith(("  - ", "Fix: ")), lines[start + 1:])
    return "\n".join([lines[start], *rest])


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CLI_CASES))
def test_bad_input_end_to_end(tmp_path, name, monkeypatch, capsys):
    """Snakemake (dry and real run) refuses before any job; the config command line, given the same
    config.yaml and overlay as a user runs it, refuses with the same message."""
    from granular_wsl.pipeline.config import main

    (config, args, overlay), expected = CLI_CASES[name]
    wd = workflow_copy(tmp_path / "wf", config)
    if overlay:
        (wd / "overlay.yaml").write_text(overlay)
    targets = [] if any(a.startswith("results/") for a in args) else TINY_TARGETS
    for mode in (["-n"], ["--cores", "1"]):
        proc = snakemake(wd, *mode, *targets, *args, timeout=120)  # --configfile takes 1+ values: last
        out = proc.stdout + proc.stderr
        assert proc.returncode != 0, f"{mode}: exit 0\n{out}"
        for part in expected:
            assert part in out, f"{mode}: {part!r} missing from:\n{out[-3000:]}"
        assert result_files(wd) == [], f"{mode}: outputs left behind: {result_files(wd)}"
        assert not (wd / "logs").exists(), f"{mode}: a job started (logs/ exists)"
    if name in NOT_THE_GATE:
        return
    monkeypatch.chdir(wd)
    capsys.readouterr()
    assert main(["overlay.yaml"] if overlay else []) == 1
    message = _refusal(capsys.readouterr().err)
    assert message and message == _refusal(out), f"config CLI:\n{message}\nSnakemake:\n{_refusal(out)}"


def test_overlay_files_checked_before_snakemake(tmp_path, capsys):
    # Snakemake reads --configfile overlays itself and reports a malformed one without a place;
    # `python -m granular_wsl.pipeline.config OVERLAY` names line and column and validates the merge
    from granular_wsl.pipeline.config import check_files, main

    repo = Path(__file__).resolve().parents[2]
    base = repo / "config.yaml"
    assert check_files([repo / "workflow" / "config" / "sweeps_full_size.yaml"], base)["sweeps"]["full_size"] is True
    tabbed = tmp_path / "tabbed.yaml"
    tabbed.write_text("sweeps:\n\tfull_size: true\n")
    with pytest.raises(ConfigError, match="line 2, column 1"):
        check_files([tabbed], base)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("sweeps:\n  full_size: maybe\n")
    assert main(["--base", str(base), str(wrong)]) == 1
    assert "sweeps.full_size: got 'maybe'" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="no such file"):
        check_files([tmp_path / "missing.yaml"], base)


# ------------------------------------------------------------------------------------ one gate
def test_no_config_check_lives_in_a_workflow_file():
    """The workflow stops a run only through the package's gate (pipeline.config), so the config
    command line refuses what Snakemake refuses: no sys.exit and no check of its own in the
    Snakefile or a rule file."""
    root = Path(__file__).resolve().parents[2]
    files = [root / "Snakefile", *sorted((root / "workflow" / "rules").glob("*.smk"))]
    exits = {f.name: f.read_text().count("sys.exit") for f in files}
    assert not {k: v for k, v in exits.items() if v}, exits
    for f in files:
        for check in ("validate_config(", "merge_files(", "unknown_target_problems(", "ConfigError"):
            assert check not in f.read_text(), f"{f.name}: {check}"
    text = (root / "workflow" / "rules" / "common.smk").read_text()
    assert re.search(r"exit_on_config_error\(\s*gate,\s*config,", text)
    text = (root / "Snakefile").read_text()
    assert "exit_on_config_error(check_yaml_file," in text and "exit_on_config_error(check_report_inputs," in text


def _gate_message(text: str) -> str:
    """The gate's message: from 'granular-wsl: invalid configuration' to the end of its list."""
    start = text.index("granular-wsl: invalid configuration")
    lines = text[start:].splitlines()
    return "\n".join([lines[0], *itertools.takewhile(lambda line: line.startswith("  - "), lines[1:])])


@pytest.mark.slow
def test_command_line_and_snakemake_refuse_the_same_configs(tmp_path, monkeypatch, capsys):
    """Every case of the catalogue as config.yaml: `python -m granular_wsl.pipeline.config` (its
    main, in this process) and `snakemake -n` both exit non-zero with the same message, and no
    job starts."""
    from granular_wsl.pipeline.config import main

    wds = {name: workflow_copy(tmp_path / name, _mutated(mutate)) for name, mutate, *_ in CASES}
    cli: dict[str, tuple[int, str]] = {}
    for name, wd in wds.items():
        monkeypatch.chdir(wd)
        capsys.readouterr()
        cli[name] = (main([]), capsys.readouterr().err)
    runs = snakemake_many([(wd, ["-n", *TINY_TARGETS]) for wd in wds.values()])
    diffs = []
    for (name, wd), smk in zip(wds.items(), runs):
        (rc, err), smk_out = cli[name], smk.stdout + smk.stderr
        if rc == 0 or smk.returncode == 0:
            diffs.append(f"{name}: exit {rc} (config CLI) / {smk.returncode} (snakemake)")
        elif _gate_message(err) != _gate_message(smk_out):
            diffs.append(f"{name}:\n{_gate_message(err)}\n  !=\n{_gate_message(smk_out)}")
    assert not diffs, "\n".join(diffs)
    for wd in wds.values():
        assert result_files(wd) == [] and not (wd / "logs").exists()
