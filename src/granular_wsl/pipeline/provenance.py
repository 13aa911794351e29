"""What made an output: package version, a fingerprint of the package's code and a stable
hash of the settings."""
from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__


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


#: the package's layers from the bottom up: each imports only those before it (docs/ARCHITECTURE.md)
LAYERS: tuple[str, ...] = ("physics", "integrate", "analysis", "studies", "plotting", "pipeline")


@lru_cache(maxsize=16)
def code_fingerprint(root: Path | None = None, layer: str | None = None) -> str:
    """sha256 (16 hex digits) of the package's code (relative path and content of every ``*.py``,
    sorted). ``layer``: only what a job of that layer runs, i.e. the layer, every layer below it
    and ``pipeline`` (the scripts' adapters), so that an edit of ``plotting/`` changes the
    fingerprint of figures but not that of simulations. The workflow passes it to every rule as a
    param, so Snakemake reruns exactly the jobs whose code changed (its default rerun triggers
    include params). ``root``: another package directory (tests)."""
    root = Path(__file__).resolve().parent.parent if root is None else Path(root)
    if layer is None:
        files = sorted(root.rglob("*.py"))
    else:
        if layer not in LAYERS:
            raise ValueError(f"code_fingerprint: unknown layer {layer!r}; layers are {LAYERS}")
        used = (*LAYERS[:LAYERS.index(layer) + 1], "pipeline")
        files = sorted([root / "__init__.py", *(f for d in used for f in (root / d).rglob("*.py"))])
    h = hashlib.sha256()
    for f in files:
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


def provenance(settings: Any) -> dict[str, str]:
    return {"package_version": __version__, "code_fingerprint": code_fingerprint(),
            "config_hash": config_hash(settings)}
