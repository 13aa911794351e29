"""The forked Snakemake runs of the tests (``wfcopy.snakemake`` through ``tests/snakefork.py
--serve``) are the CLI's runs: the same exit code, plan and messages as ``python -m snakemake`` in
a fresh interpreter, the environment given and nothing of the server's; a run past its time-out
is killed and reported as ``subprocess.TimeoutExpired``, and the next run still works."""
from __future__ import annotations

import os
import subprocess
import time

import pytest
import yaml
from wfcopy import SNAKEMAKE, TINY_TARGETS, planned_jobs, snakemake, workflow_copy


def _fresh(wd, *args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SNAKEMAKE, *args], cwd=wd, capture_output=True, text=True, timeout=300, check=False,
                          env={**(os.environ if env is None else env), "PYTHONDONTWRITEBYTECODE": "1"})


@pytest.fixture(scope="module")
def wd(tmp_path_factory):
    return workflow_copy(tmp_path_factory.mktemp("snakefork"))


@pytest.mark.slow
def test_a_forked_dry_run_plans_what_the_cli_plans(wd):
    forked, fresh = (f(wd, "-n", "--cores", "2", *TINY_TARGETS) for f in (snakemake, _fresh))
    assert forked.returncode == fresh.returncode == 0, forked.stderr[-2000:]
    assert planned_jobs(forked.stdout + forked.stderr) == planned_jobs(fresh.stdout + fresh.stderr) != set()


@pytest.mark.slow
def test_a_forked_run_refuses_a_bad_config_with_the_clis_message(tmp_path):
    cfg = yaml.safe_load((workflow_copy(tmp_path / "a") / "config.yaml").read_text())
    cfg["precompression_N"] = -1.0
    bad = workflow_copy(tmp_path / "b", cfg)
    forked, fresh = (f(bad, "-n", "--cores", "1") for f in (snakemake, _fresh))
    assert forked.returncode == fresh.returncode != 0
    message = [line for line in fresh.stderr.splitlines() if "precompression_N" in line]
    assert message and all(line in forked.stderr for line in message), forked.stderr[-2000:]


@pytest.mark.slow
def test_a_forked_run_has_the_environment_it_is_given(wd, tmp_path):
    # SNAKEMAKE_PROFILE, which the CLI reads when it parses its arguments, names a profile with an
    # option that does not exist: the run given it fails on it, the next run (without it) plans
    profile = tmp_path / "profile"
    profile.mkdir()
    (profile / "config.yaml").write_text("no-such-option-xyz: 1\n")
    args = ("-n", "--cores", "1", *TINY_TARGETS)
    given = snakemake(wd, *args, env={**os.environ, "SNAKEMAKE_PROFILE": str(profile)})
    assert given.returncode != 0 and "--no-such-option-xyz" in given.stderr, given.stderr[-2000:]
    after = snakemake(wd, *args)
    assert after.returncode == 0, after.stderr[-2000:]


@pytest.mark.slow
def test_a_forked_run_past_its_time_out_is_killed_and_the_next_runs(wd):
    # the tiny scene's chain of jobs (chain, eigenmodes, simulation, PSD: several seconds) stopped
    # after 1 s: its last tables are never written (a run left to finish would write them)
    assert not any((wd / t).exists() for t in TINY_TARGETS)
    t0 = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired):
        snakemake(wd, "--cores", "1", *TINY_TARGETS, timeout=1.0)
    assert time.monotonic() - t0 < 30
    time.sleep(2.0)
    assert not all((wd / t).exists() for t in TINY_TARGETS)
    # the server answers the next run; Snakemake itself reports the killed run's outputs as
    # incomplete, as after any hard kill
    after = snakemake(wd, "-n", "--cores", "1", "--rerun-incomplete", *TINY_TARGETS)
    assert after.returncode == 0, after.stdout[-2000:] + after.stderr[-2000:]
