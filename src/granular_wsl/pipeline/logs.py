"""Logging for workflow scripts: one logger writing to the rule's ``log:`` file and stderr, and
the job's provenance on every table it writes.

Snakemake copies ``script:`` files before running them, so scripts cannot import sibling
modules; this is the one shared helper they use, called first by every script. It takes the
``snakemake`` object but does not import Snakemake.
"""
from __future__ import annotations

import logging
import sys
from typing import Any

from .io import set_table_provenance
from .provenance import job_provenance


def script_logger(smk: Any) -> logging.Logger:
    """Logger for a rule's script; uncaught exceptions are written to the log too. Also sets what
    every table the job writes records (``pipeline.provenance.job_provenance``, written by
    ``pipeline.io.write_csv``)."""
    set_table_provenance(job_provenance(smk))
    name = f"granular_wsl.rule.{getattr(smk, 'rule', 'script')}"
    logger = logging.getLogger(name)
    logger.setLevel(logging.INFO)
    logger.handlers.clear()
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s")
    logs = list(getattr(smk, "log", []) or [])
    if logs:
        fh = logging.FileHandler(logs[0], mode="w")
        fh.setFormatter(fmt)
        logger.addHandler(fh)
    sh = logging.StreamHandler(sys.stderr)
    sh.setFormatter(fmt)
    logger.addHandler(sh)

    def hook(tp, value, tb):  # type: ignore[no-untyped-def]
        logger.error("failed: %s", value, exc_info=(tp, value, tb))

    sys.excepthook = hook
    return logger
