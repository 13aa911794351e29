"""The paper's problem for the benchmarks, from the repository's config.yaml (scene ``chirp``),
so every benchmark runs on exactly the chain, material and drive the pipeline uses."""
from __future__ import annotations

from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import Sequence

from granular_wsl.pipeline.config import problem_from_config
from granular_wsl.studies.problem import Problem

ROOT = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def paper() -> Problem:
    """The verification problem of config.yaml's ``chirp`` scene."""
    return problem_from_config(ROOT / "config.yaml", "chirp")


def paper_problem(duration_s: float, angles_deg: Sequence[float] | None = None, sweep_s: float | None = None):
    """(chain, chirp, model) of the paper over ``duration_s`` (amplitude for the scene's wall force)."""
    pr = paper() if angles_deg is None else replace(paper(), angles_deg=tuple(float(a) for a in angles_deg))
    return pr.at(duration_s, sweep_s)


def paper_angles(n_contacts: int) -> list[float]:
    """The paper chain's angles extended to ``n_contacts``: its graded head, then its last two
    angles (the uniform dimer) repeated."""
    a = list(paper().angles_deg)
    if n_contacts <= len(a):
        return a[:n_contacts]
    tail = a[-2:]
    return a + [tail[i % 2] for i in range(n_contacts - len(a))]
