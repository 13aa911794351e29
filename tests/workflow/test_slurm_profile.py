"""The SLURM profile (profiles/slurm) dry-runs: the executor plugin loads, every job of the
default target gets the profile's resources, sweep points are batched into group jobs.

What this cannot test without a cluster: the sbatch/sacct calls themselves (no SLURM here);
`-n` never instantiates the executor, it only resolves the profile, the DAG and resources.
"""
from __future__ import annotations

import importlib.util
import re

import pytest
import yaml
from helpers.ci import in_ci, skip_or_fail
from wfcopy import ROOT, snakemake, workflow_copy

PROFILE = ROOT / "profiles" / "slurm"


@pytest.fixture(autouse=True)
def _plugin():
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        skip_or_fail("snakemake-executor-plugin-slurm not installed (pip install -e '.[slurm]')", in_ci(),
                     "CI installs the [test] extra, which brings it")


def _profile() -> dict:
    with open(PROFILE / "config.yaml") as f:
        return yaml.safe_load(f)


def _at_attempt(expr: str | int, attempt: int = 1) -> int:
    return int(eval(str(expr), {"__builtins__": {}}, {"attempt": attempt}))  # "30 * attempt"


def _jobs(dry_run_output: str) -> list[tuple[str, dict[str, str]]]:
    """(rule, resources) of every job block printed by `snakemake -n`."""
    out = []
    for block in re.split(r"\n\s*\[[^\]]+\]\n", dry_run_output):
        rule = re.search(r"^\s*(?:local)?rule (\w+):", block, re.M)
        res = re.search(r"^\s*resources: (.*)$", block, re.M)
        if rule and res:
            out.append((rule.group(1), dict(kv.split("=", 1) for kv in res.group(1).split(", "))))
    return out


@pytest.fixture(scope="module")
def dry_run(tmp_path_factory):
    wd = workflow_copy(tmp_path_factory.mktemp("slurm"), (ROOT / "config.yaml").read_text())
    proc = snakemake(wd, "-n", "--profile", str(PROFILE), timeout=180)
    return wd, proc


def test_profile_dry_run_succeeds(dry_run):
    _, proc = dry_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    assert f"Using profile {PROFILE}" in out and "This was a dry-run" in out


def test_every_job_gets_the_profile_resources(dry_run):
    _, proc = dry_run
    prof = _profile()
    jobs = _jobs(proc.stdout + proc.stderr)
    assert len(jobs) > 20  # the whole default target
    for rule, res in jobs:
        if rule == "all":
            continue
        want = {**prof["default-resources"], **(prof["set-resources"].get(rule) or {})}
        assert int(res["runtime"]) == _at_attempt(want["runtime"]), (rule, res)
        assert int(res["mem_mb"]) == _at_attempt(want["mem_mb"]), (rule, res)
        assert int(res["cpus_per_task"]) == int(want["cpus_per_task"]), (rule, res)
    assert any(rule == "simulate" and res["mem_mb"] == "2000" for rule, res in jobs)


def test_profile_rules_exist(dry_run):
    """A renamed rule would silently fall back to the defaults: every rule the profile names exists
    (as a rule of workflow/rules/, and as a job of the default target's dry run)."""
    _, proc = dry_run
    rules = set()
    for smk in [ROOT / "Snakefile", *(ROOT / "workflow" / "rules").glob("*.smk")]:
        rules |= set(re.findall(r"^(?:local)?rule (\w+):", smk.read_text(), flags=re.M))
    assert {rule for rule, _ in _jobs(proc.stdout + proc.stderr)} <= rules
    prof = _profile()
    grouped = {g.split("=")[0] for g in prof["groups"]}
    assert set(prof["set-resources"]) <= rules, set(prof["set-resources"]) - rules
    assert grouped <= rules, grouped - rules


def test_sweep_points_are_batched(dry_run):
    _, proc = dry_run
    out = proc.stdout + proc.stderr
    if "rule sweep_" not in out:
        pytest.skip("the default configuration requests no sweep points")
    assert "Group job sweeps" in out
