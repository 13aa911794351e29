"""What CI promises the tests, and skipping that turns into failing there.

``.ci/run`` regenerates every table and figure (``snakemake --cores 2``) before ``pytest`` and,
as root, starts the one-node SLURM cluster of ``tests/cluster/local_slurm.sh``. Tests that need
those skip elsewhere with the reason; in CI a missing result or a cluster that is not up is a
failure, so a green CI cannot hide them.

CI is announced by ``GRANULAR_WSL_CI=1`` (``.ci/run`` sets it) or ``CI=true`` (the convention of
hosted CI services); ``GRANULAR_WSL_EXPECT_RESULTS=1`` asks for the results alone (after a local
``snakemake --cores 2``).
"""
from __future__ import annotations

import os
from typing import NoReturn

import pytest


def in_ci() -> bool:
    return os.environ.get("GRANULAR_WSL_CI") == "1" or os.environ.get("CI", "").strip().lower() == "true"


def results_expected() -> bool:
    """results/ of a full pipeline run must exist (CI runs the pipeline before the tests)."""
    return in_ci() or os.environ.get("GRANULAR_WSL_EXPECT_RESULTS") == "1"


def cluster_expected() -> bool:
    """The local SLURM cluster must be up: CI as root (``.ci/run`` starts it)."""
    return in_ci() and os.geteuid() == 0


def skip_or_fail(reason: str, expected: bool, why_expected: str) -> NoReturn:
    """Skip with ``reason``; fail instead where the thing is ``expected`` (``why_expected`` says why)."""
    if expected:
        pytest.fail(f"{reason}; {why_expected}", pytrace=False)
    pytest.skip(reason)
