"""What made an output: package version, a fingerprint of the package's code and a stable
hash of the settings."""
from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__


def _default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)


def config_hash(settings: Any) -> str:
    """sha256 (16 hex digits) of the settings as canonical JSON (sorted keys)."""
    blob = json.dumps(settings, sort_keys=True, default=_default, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@lru_cache(maxsize=4)
def code_fingerprint(root: Path | None = None) -> str:
    """sha256 (16 hex digits) of every ``*.py`` file of the installed package (relative path and
    content, sorted): changes whenever the physics or analysis code does, whatever the version
    string says. The workflow passes it to every rule as a param, so Snakemake reruns the jobs
    after a code change (its default rerun triggers include params). ``root``: another
    package directory (tests)."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def provenance(settings: Any) -> dict[str, str]:
    return {"package_version": __version__, "code_fingerprint": code_fingerprint(),
            "config_hash": config_hash(settings)}
