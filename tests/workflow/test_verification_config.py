"""The verification studies take their problem from a scene of the config: changing the
material reruns them and changes their numbers (they once ran on constants of their own)."""
from __future__ import annotations

import pytest
import yaml
from wfcopy import snakemake, tiny_config, workflow_copy

from granular_wsl.pipeline.io import read_csv

pytestmark = pytest.mark.slow

TABLE = "results/tables/stability.csv"


def test_stability_table_follows_the_material(tmp_path):
    cfg = tiny_config()
    cfg["numerics"]["stability"] = {"scene": "tiny_chirp", "duration_s": 1.0e-3, "stiff_duration_s": 4.0e-4,
                                    "undamped_duration_s": 2.0e-3, "undamped_sweep_s": 5.0e-4}
    wd = workflow_copy(tmp_path / "wf", cfg)
    run = snakemake(wd, "--cores", "2", TABLE)
    assert run.returncode == 0, run.stderr[-3000:]
    before = read_csv(wd / TABLE).set_index("case")
    assert before.loc["paper", "description"].startswith("control: chain tiny, F0 = 100 N")
    assert bool(before["passed"].all()), before[["passed", "criterion"]].to_string()

    cfg["material"]["youngs_modulus"] = 1.44e+11  # twice as stiff: every frequency x 2^(1/3)
    (wd / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))
    plan = snakemake(wd, "-n", "--cores", "2", TABLE)
    assert plan.returncode == 0 and "rule stability" in plan.stdout, plan.stdout[-2000:]
    run = snakemake(wd, "--cores", "2", TABLE)
    assert run.returncode == 0, run.stderr[-3000:]
    after = read_csv(wd / TABLE).set_index("case")
    # the stiffer chain has a higher top eigenfrequency: the explicit method takes more steps
    assert after.loc["paper", "n_steps"] > before.loc["paper", "n_steps"]
    assert after.loc["angle_90deg", "n_steps"] > before.loc["angle_90deg", "n_steps"]


def test_a_study_duration_shorter_than_the_taper_is_refused(tmp_path):
    # the study sweeps the scene's chirp over its own durations: shorter than the two tapers is
    # refused before any job runs, naming the key, the value and the fix
    cfg = tiny_config()
    cfg["numerics"]["stability"] = {"scene": "tiny_chirp", "stiff_duration_s": 5.0e-5}
    wd = workflow_copy(tmp_path / "wf", cfg)
    run = snakemake(wd, "-n", "--cores", "1", TABLE)
    assert run.returncode != 0
    assert "numerics.stability.stiff_duration_s = 5e-05" in run.stderr and "Fix: make it >= 0.0004 s" in run.stderr
