"""The paper's problem for the tests, taken from the repository's config.yaml (scene ``chirp``:
the paper's chain, material, F0, boundary, damping and 0.55 N chirp), never typed into a test."""
from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import Sequence

from granular_wsl.pipeline.config import problem_from_config
from granular_wsl.studies.problem import Problem

ROOT = Path(__file__).resolve().parents[2]


@lru_cache(maxsize=1)
def paper() -> Problem:
    """The verification problem of config.yaml's ``chirp`` scene."""
    return problem_from_config(ROOT / "config.yaml", "chirp")


def paper_problem(duration_s: float, angles_deg: Sequence[float] | None = None, sweep_s: float | None = None):
    """(chain, chirp, model) of the paper over ``duration_s`` (the chirp sweeps over ``sweep_s``,
    default the whole run; amplitude for 0.55 N at the wall), optionally with other angles."""
    pr = paper() if angles_deg is None else replace(paper(), angles_deg=tuple(float(a) for a in angles_deg))
    return pr.at(duration_s, sweep_s)
