"""The paper's numbers appear beside a scene's only when the scene is the paper's system (issue 21,
group 5): through the Snakemake CLI on a chain that is not the paper's."""
from __future__ import annotations

import numpy as np
import pytest
from wfcopy import snakemake, tiny_config, workflow_copy

from granular_wsl.pipeline.io import read_csv

pytestmark = pytest.mark.slow

TABLE = "results/tables/experiment_vs_simulation.csv"


def test_paper_values_only_beside_the_papers_system(tmp_path):
    cfg = tiny_config()
    cfg["scenes"]["tiny_chirp"]["products"].append("experiment")  # the 5-particle chain: not the paper's
    cfg["scenes"]["chirp"]["products"] = ["eigen", "psd", "wsl_peaks"]  # keep the paper's 40 ms scene out
    cfg["figures"].update(psd_scene=None, spacetime=[])
    wd = workflow_copy(tmp_path / "wf", cfg)
    run = snakemake(wd, "--cores", "2", TABLE, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    t = read_csv(wd / TABLE)
    assert set(t["scene"]) == {"tiny_chirp"} and "WSL1" in set(t["label"])
    # the contract columns stay, empty, with the reason beside them
    assert np.isnan(t[["paper_sim_freq_hz", "paper_exp_freq_hz", "paper_rel_error"]].to_numpy(float)).all()
    reason = t["paper_comparison"].iloc[0]
    assert reason.startswith("not the paper's system (its chain (5 particles) is not the paper's (21 particles")
    assert "Set scenes.tiny_chirp.paper_ref to compare anyway" in reason
