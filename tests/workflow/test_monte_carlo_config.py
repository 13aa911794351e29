"""The angle-tolerance Monte Carlo's config: job count from n_samples / batch_size, and the
semantic checks of common_sweeps.smk (key, value, fix; non-zero exit before any job)."""
from __future__ import annotations

import copy
import math

import pytest
import yaml
from wfcopy import ROOT, result_files, snakemake, workflow_copy

TARGET = "results/tables/angle_tolerance.csv"


@pytest.fixture(scope="module")
def shipped():
    with open(ROOT / "config.yaml") as f:
        return yaml.safe_load(f)


def _with(cfg, **grid):
    cfg = copy.deepcopy(cfg)
    cfg["sweeps"]["angle_tolerance"]["default"].update(grid)
    return cfg


@pytest.mark.slow
@pytest.mark.parametrize("n_samples,batch_size", [(500, 250), (1001, 100), (7, 50)])
def test_jobs_are_ceil_n_samples_over_batch_size(tmp_path, shipped, n_samples, batch_size):
    wd = workflow_copy(tmp_path, _with(shipped, half_widths_deg=[0.625, 1.25], n_samples=n_samples,
                                       batch_size=batch_size))
    r = snakemake(wd, "-n", "--cores", "1", TARGET)
    assert r.returncode == 0, r.stderr[-2000:]
    jobs = [ln for ln in r.stdout.splitlines() if ln.split()[:1] == ["sweep_angle_tolerance"]]
    assert jobs and int(jobs[0].split()[1]) == 2 * math.ceil(n_samples / batch_size)


@pytest.mark.slow
@pytest.mark.parametrize("grid,key,value", [
    ({"batch_size": 0}, "sweeps.angle_tolerance.default.batch_size", "0"),
    ({"n_samples": 1}, "sweeps.angle_tolerance.default.n_samples", "1"),
    ({"nonlinear_every": -1}, "sweeps.angle_tolerance.default.nonlinear_every", "-1"),
])
def test_bad_sizes_are_refused_naming_key_value_and_fix(tmp_path, shipped, grid, key, value):
    wd = workflow_copy(tmp_path, _with(shipped, **grid))
    r = snakemake(wd, "--cores", "1", TARGET)
    assert r.returncode != 0
    assert f"{key}: got {value}" in r.stderr + r.stdout and "Fix:" in r.stderr + r.stdout
    assert result_files(wd) == []


@pytest.mark.slow
def test_a_solver_simulate_batch_cannot_run_is_refused(tmp_path, shipped):
    cfg = copy.deepcopy(shipped)
    cfg["sweeps"]["angle_tolerance"]["solver"]["method"] = "DOP853"
    r = snakemake(workflow_copy(tmp_path, cfg), "-n", "--cores", "1", TARGET)
    assert r.returncode != 0
    assert "sweeps.angle_tolerance.solver.method: got 'DOP853'" in r.stderr + r.stdout
