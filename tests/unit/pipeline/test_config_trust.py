"""Validation that covers what can be known before any job runs: recordings keys, names safe
for paths and wildcards, WSL labels from the eigenmodes, PSD windows against durations, list
lengths with their minimum; overlay merging that says what it redefined and refuses hybrids."""
from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from wfcopy import ROOT, SCHEMA, tiny_config

from granular_wsl.pipeline.config import (
    ConfigError,
    check_files,
    check_report_inputs,
    exit_on_config_error,
    gate,
    main,
    merge_files,
    validate_config,
)


def _problems(cfg) -> str:
    with pytest.raises(ConfigError) as err:
        validate_config(cfg, SCHEMA)
    return str(err.value)


def test_recordings_key_must_name_a_scene_with_the_experiment_product(tmp_path: Path) -> None:
    cfg = tiny_config()
    cfg["experiment"] = {"recordings": {"tiny_chrip": str(tmp_path)}}
    msg = _problems(cfg)
    assert "(1 problem)" in msg and "experiment.recordings.tiny_chrip: unknown scene 'tiny_chrip'" in msg
    assert "'tiny_chirp'" in msg and "Fix:" in msg
    cfg = tiny_config()
    cfg["experiment"] = {"recordings": {"tiny_pulse": str(tmp_path)}}  # no `experiment` product
    msg = _problems(cfg)
    assert "scene 'tiny_pulse' does not list the product 'experiment'" in msg
    assert "Fix: add 'experiment' to scenes.tiny_pulse.products" in msg
    cfg["scenes"]["tiny_pulse"]["products"].append("experiment")
    msg = _problems(cfg)  # the folder has no manifest: refused by the same gate (it was a .smk check)
    assert "(1 problem)" in msg and f"experiment.recordings.tiny_pulse: no LDV manifest at {tmp_path}" in msg
    assert "Fix:" in msg


@pytest.mark.parametrize("section, bad", [("chains", "x(1"), ("chains", "a/b"), ("scenes", "my scene"),
                                          ("scenes", "a.b"), ("designs", "lin-ear")])
def test_names_must_be_safe_for_paths_and_wildcards(section: str, bad: str) -> None:
    cfg = tiny_config()
    if section == "chains":
        cfg["chains"][bad] = cfg["chains"].pop("tiny")
        for sc in ("tiny_chirp", "tiny_pulse"):
            cfg["scenes"][sc]["chain"] = bad
    elif section == "scenes":
        cfg["scenes"][bad] = cfg["scenes"].pop("tiny_chirp")
    else:
        cfg["designs"][bad] = cfg["designs"].pop("linear")
        for sc in cfg["scenes"].values():
            if sc["chain"] == "linear":
                sc["chain"] = bad
    msg = _problems(cfg)
    assert f"{section}.{bad}: the name {bad!r} may contain only letters, digits and '_'" in msg, msg
    assert "Fix: rename it" in msg


def test_wildcard_constraints_escape_the_names() -> None:
    text = (ROOT / "workflow" / "rules" / "common.smk").read_text()
    assert "re.escape(n) for n in names" in text
    for f in (ROOT / "workflow" / "rules").glob("*.smk"):
        assert '"|".join(' not in f.read_text().replace('"|".join(re.escape', ""), f.name


def test_unknown_wsl_label_is_found_from_the_eigenmodes() -> None:
    cfg = tiny_config()
    cfg["scenes"]["tiny_pulse"]["excitation"]["f_center_hz"] = "WSL7"
    msg = _problems(cfg)
    assert "(1 problem)" in msg
    assert "scenes.tiny_pulse.excitation.f_center_hz: got 'WSL7'" in msg and "['WSL1']" in msg and "Fix:" in msg
    cfg["scenes"]["tiny_pulse"]["excitation"]["f_center_hz"] = "WSL1"
    validate_config(cfg, SCHEMA)


def test_wsl_label_on_a_designed_chain_is_checked_too() -> None:
    """A design given by hand (here the linear fit's values) is built from its design in
    validation; its eigenmodes hold no state that passes the WSL criteria, so a pulse centred at
    'WSL1' on it is refused. On the fitted 'linear' design, whose angles exist only after rule
    design_fit, a label is refused before the run."""
    cfg = tiny_config()
    cfg["designs"]["by_hand"] = {"profile": "linear", "f_b_start_hz": 2.0e4, "f_b_end_hz": 1.9e4,
                                 "graded_contacts": "odd", "soft_angle_deg": 90.0}
    cfg["scenes"]["on_design"] = copy.deepcopy({**cfg["scenes"]["tiny_pulse"], "chain": "by_hand"})
    msg = _problems(cfg)
    assert "(1 problem)" in msg and "scenes.on_design.excitation.f_center_hz: got 'WSL1'" in msg
    assert "chain 'by_hand'" in msg and "no WSL" in msg and "Fix: give the centre frequency in Hz" in msg
    cfg["scenes"]["on_design"]["chain"] = "linear"
    msg = _problems(cfg)
    assert "(1 problem)" in msg and "chain 'linear' is a fitted design (designs.linear)" in msg
    assert "Fix: give the centre frequency in Hz" in msg
    cfg["scenes"]["on_design"]["excitation"]["f_center_hz"] = 1.8e4
    validate_config(cfg, SCHEMA)


def test_a_fitted_key_given_by_hand_is_refused_before_any_job() -> None:
    cfg = tiny_config()
    cfg["designs"]["linear"]["f_b_end_hz"] = 1.9e4
    msg = _problems(cfg)
    assert "designs.linear.f_b_end_hz: given (19000.0), but its search: block fits it" in msg
    assert "Fix: remove designs.linear.f_b_end_hz" in msg


def test_shipped_config_labels_resolve() -> None:
    with open(ROOT / "config.yaml") as f:
        validate_config(yaml.safe_load(f), SCHEMA)  # pulse_wsl1, pulse_wsl2 on the paper chain


@pytest.mark.parametrize("where", ["global", "scene"])
def test_psd_window_after_the_end_of_the_scene(where: str) -> None:
    cfg = tiny_config()
    if where == "global":
        cfg["psd"]["t_start_s"] = 0.5  # beyond every scene of the config
    else:
        cfg["scenes"]["tiny_chirp"]["psd"] = {"t_start_s": 0.004}
    msg = _problems(cfg)
    key = "psd.t_start_s = 0.5" if where == "global" else "scenes.tiny_chirp.psd.t_start_s = 0.004"
    assert key in msg and "0 <= t_start_s < 0.003" in msg and "Fix:" in msg, msg


def test_too_short_list_names_the_minimum() -> None:
    cfg = tiny_config()
    cfg["chains"]["tiny"] = {"angles_deg": [40.0]}
    msg = _problems(cfg)
    assert "is too short" not in msg
    assert "chains.tiny.angles_deg: got [40.0] (1 item); needs at least 2 items. Fix: give at least 2 items" in msg, msg


# ------------------------------------------------------------------------------------ overlays
def _overlay(tmp_path: Path, name: str, data) -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data))
    return p


def test_overlay_redefining_a_scene_is_reported(tmp_path: Path, capsys) -> None:
    a = _overlay(tmp_path, "a.yaml", {"scenes": {"chirp": {"duration_s": 0.03}}})
    b = _overlay(tmp_path, "b.yaml", {"scenes": {"chirp": {"excitation": {"sweep_s": 0.025}}}})
    merged, notes = merge_files([a, b], ROOT / "config.yaml")
    assert merged["scenes"]["chirp"]["duration_s"] == 0.03
    assert len(notes) == 2
    assert f"{a} redefines scene 'chirp' of {ROOT / 'config.yaml'}: scenes.chirp.duration_s" in notes[0]
    assert f"{b} redefines scene 'chirp'" in notes[1] and "scenes.chirp.excitation.sweep_s" in notes[1]
    assert main(["--base", str(ROOT / "config.yaml"), str(a), str(b)]) == 0
    err = capsys.readouterr().err
    assert "b.yaml redefines scene 'chirp'" in err and "excitation.sweep_s" in err


def test_overlays_mixing_two_excitation_kinds_are_refused(tmp_path: Path) -> None:
    a = _overlay(tmp_path, "a.yaml", {"scenes": {"drive": {
        "chain": "paper", "duration_s": 0.03, "products": ["psd"],
        "excitation": {"kind": "chirp", "sweep_s": 0.02, "amplitude": {"max_force_N": 0.55}}}}})
    b = _overlay(tmp_path, "b.yaml", {"scenes": {"drive": {"excitation": {
        "kind": "gmsp", "f_center_hz": 1.8e4, "fwhm_s": 8.2e-4}}}})
    with pytest.raises(ConfigError) as err:
        check_files([a, b], ROOT / "config.yaml")
    msg = str(err.value)
    assert f"{b}: scenes.drive.excitation.kind = 'gmsp' redefines scene 'drive' of {a}" in msg
    assert "'chirp'" in msg and "Fix: give the gmsp scene a new name" in msg
    check_files([a], ROOT / "config.yaml")  # the first alone is fine


# ------------------------------------------------------------------------------------ the gate
def test_gate_checks_the_merge_the_config_and_the_targets(tmp_path: Path, capsys, monkeypatch) -> None:
    base = ROOT / "config.yaml"
    a = _overlay(tmp_path, "a.yaml", {"scenes": {"chirp": {"duration_s": 0.03}}})
    merged, _ = merge_files([a], base)
    assert gate(merged, base=base, overlays=[a, base], schema=SCHEMA) is merged  # base as overlay: skipped
    assert "scenes" in merged and merged["solver"]["method"]  # validated in place, defaults filled
    assert capsys.readouterr().err.splitlines() == [
        f"granular-wsl: {a} redefines scene 'chirp' of {base}: scenes.chirp.duration_s"]
    # a merge that mixes two drives is refused although the config given is valid
    b = _overlay(tmp_path, "b.yaml", {"scenes": {"pulse_wsl1": {"excitation": {"kind": "chirp", "sweep_s": 0.002}}}})
    with pytest.raises(ConfigError, match="scenes.pulse_wsl1.excitation.kind = 'chirp' redefines scene 'pulse_wsl1'"):
        gate(merge_files([], base)[0], base=base, overlays=[b], schema=SCHEMA)
    # Snakemake passes overlays as absolute paths: one in the working directory is named as typed
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as err:
        gate(merge_files([], base)[0], base=base, overlays=[b.resolve()], schema=SCHEMA)
    assert str(err.value).startswith("b.yaml: scenes.pulse_wsl1") and "new name in b.yaml" in str(err.value)
    with pytest.raises(ConfigError) as err:
        gate(merge_files([], base)[0], base=base, schema=SCHEMA,
             targets=["-n", "results/sims/chirp.h5", "results/sims/chrip.h5", "results/tables/eigenmodes_papr.csv"])
    lines = str(err.value).splitlines()
    assert len(lines) == 2 and lines[0].startswith("target results/sims/chrip.h5: unknown scene 'chrip'"), lines
    assert "Fix: request one of them or define the scene under 'scenes:'" in lines[0] and "'papr'" in lines[1]


def test_report_inputs_listed_only_for_a_report_of_the_default_target(tmp_path: Path) -> None:
    have, lack = tmp_path / "have.csv", [str(tmp_path / "b.csv"), str(tmp_path / "a.csv")]
    have.write_text("x\n")
    targets = [str(have), *lack, lack[0]]
    check_report_inputs(["-n", "--cores", "2"], targets)  # no report: no check
    check_report_inputs(["--report", "r.html", "results/tables/claims.csv"], targets)  # explicit target
    check_report_inputs(["--report=r.html"], [str(have)])
    with pytest.raises(ConfigError) as err:
        check_report_inputs(["--report", "r.html"], targets)
    msg = str(err.value)
    assert msg.startswith("the report needs the outputs of a complete run; 2 files are missing:\n"), msg
    assert f"  - {lack[1]}\n  - {lack[0]}\n" in msg and str(have) not in msg
    assert "Fix: build them with `snakemake --cores 2`" in msg


def test_exit_on_config_error_prints_the_message_and_exits_1(capsys) -> None:
    def refuse(key: str) -> None:
        raise ConfigError(f"{key}: got -1.0; must be > 0.")

    assert exit_on_config_error(lambda x, y=0: x + y, 1, y=2) == 3
    with pytest.raises(SystemExit) as stop:
        exit_on_config_error(refuse, "material.density")
    assert stop.value.code == 1
    assert capsys.readouterr().err == "granular-wsl: material.density: got -1.0; must be > 0.\n"
