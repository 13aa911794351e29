"""What made an output: package version and a stable hash of the settings."""
from __future__ import annotations

import hashlib
import json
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


def provenance(settings: Any) -> dict[str, str]:
    return {"package_version": __version__, "config_hash": config_hash(settings)}
