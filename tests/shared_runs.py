"""The runs the workflow tests share, started as early as possible (fixtures and hooks in
tests/conftest.py).

* ``pipeline_run``: the results of one pipeline run of every rule and the configuration that made
  them. Where the repository's own results are expected (CI: ``.ci/run`` has just run
  ``snakemake --cores 2`` on the shipped config.yaml; tests/helpers/ci.py), that is the
  repository itself, checked to be complete and current (``snakemake -n`` plans nothing).
  Elsewhere it is one run of the shrunk configuration (``wfcopy.shrunk_config``) in a private
  copy. Read by test_every_rule.py (the tables of every rule) and test_slurm_cluster.py (the
  reference its cluster runs must equal byte for byte).
* Runs are started when collection ends, if a selected test needs them (``wfcopy.EARLY``): they
  then run while the unit tests run, and the fixture only waits for what is left.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import yaml
from wfcopy import (
    ROOT,
    TARGETS,
    Background,
    background,
    planned_jobs,
    scratch,
    shrunk_config,
    snakemake,
    start_early,
    workflow_copy,
)

PIPELINE_TIMEOUT_S = 1800


@dataclass(frozen=True)
class PipelineRun:
    wd: Path  # Snakefile, config.yaml and results/ of the run
    config_text: str  # its config.yaml, as written
    shrunk: bool  # the shrunk configuration (not the shipped one)
    job: Background | None  # the run itself (None: the repository's results, made before pytest)

    @property
    def config(self) -> dict:
        return yaml.safe_load(self.config_text)


@functools.lru_cache(maxsize=1)
def pipeline_plan() -> PipelineRun:
    """Which pipeline run the tests read; a private run is started here (once)."""
    from helpers.ci import results_expected

    if results_expected():
        return PipelineRun(ROOT, (ROOT / "config.yaml").read_text(), False, None)
    wd = workflow_copy(scratch("granular-wsl-pipeline-run-"), shrunk_config())
    job = background(wd, ["--cores", "2", *TARGETS], PIPELINE_TIMEOUT_S, label="shared pipeline run (shrunk)").start()
    return PipelineRun(wd, (wd / "config.yaml").read_text(), True, job)


start_early("pipeline_run", pipeline_plan)


def wait_for_pipeline_run() -> PipelineRun:
    """The shared run, finished and checked (the ``pipeline_run`` fixture)."""
    run = pipeline_plan()
    if run.job is not None:
        res = run.job.result()
        assert res.returncode == 0, f"the shared pipeline run failed ({run.wd}):\n{res.stdout[-4000:]}"
    else:  # the repository's results: complete and made by this code and config
        res = snakemake(run.wd, "-n", "--cores", "2", *TARGETS, timeout=300)
        assert res.returncode == 0, res.stderr[-3000:]
        stale = planned_jobs(res.stdout + res.stderr)
        assert not stale, (f"results/ is not the output of this code and config.yaml ({len(stale)} jobs to run, "
                           f"e.g. {sorted(stale)[:5]}): run snakemake --cores 2 first")
    return run
