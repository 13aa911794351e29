"""What made an output: the package version, a fingerprint of the package's code, a stable hash
of the settings, and what made the outputs of one workflow job (its rule, params, code
fingerprint and physical settings: the provenance lines of its tables, ``pipeline.io``). The
code fingerprint that decides reruns is ``pipeline.closure``'s, per workflow script."""
from __future__ import annotations

import hashlib
import json
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import __version__

_ROOT = Path(__file__).resolve().parent.parent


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
def code_fingerprint(root: Path | None = None) -> str:
    """sha256 (16 hex digits) of the whole package's code (relative path and content of every
    ``*.py``, sorted): the package state an output was made with (stored in HDF5 attributes and
    figure metadata). Reruns follow ``pipeline.closure.script_fingerprints``, not this. ``root``: another
    package directory (tests)."""
    root = _ROOT if root is None else Path(root)
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


# ------------------------------------------------------------------------------ job provenance
#: keys of a chain's or a scene's physical settings, as resolved by pipeline.resolve
PHYSICS_KEYS = ("chain", "material", "precompression_N", "boundary", "eccentricity")


def physical_settings(params: Mapping[str, Any], label: str = "job") -> dict[str, dict[str, Any]]:
    """The material, F0 and boundary of every chain or scene found in a job's params: each mapping
    holding ``material`` and ``precompression_N`` (a resolved scene, a chain's settings, a rule's own
    params), keyed by its ``scene`` or ``chain`` entry, else by the key it sits under."""
    found: dict[str, dict[str, Any]] = {}

    def walk(node: Any, where: str) -> None:
        if isinstance(node, Mapping):
            if "material" in node and "precompression_N" in node:
                name = node.get("scene") or node.get("chain") or where
                found[str(name)] = {k: node[k] for k in PHYSICS_KEYS if k in node}
                return
            for k, v in node.items():
                walk(v, str(k))
        elif isinstance(node, (list, tuple)):
            for v in node:
                walk(v, where)

    walk(params, label)
    return found


def job_provenance(smk: Any) -> dict[str, Any]:
    """What made the outputs of a Snakemake job (the ``snakemake`` object of a ``script:``): the
    package version, the rule and its wildcards, the hash of its params, the code fingerprint its
    rule passes as ``params.code``, and the physical settings among its params."""
    params = dict(smk.params.items()) if hasattr(smk, "params") else {}
    code = params.pop("code", None)
    wildcards = {k: str(v) for k, v in smk.wildcards.items()} if hasattr(smk, "wildcards") else {}
    rule = str(getattr(smk, "rule", "script"))
    label = ",".join(f"{k}={v}" for k, v in wildcards.items()) or rule
    return {"package_version": __version__, "rule": rule, "wildcards": wildcards,
            "config_hash": config_hash(params), "code_fingerprint": code,
            "physics": physical_settings(params, label)}


def provenance(settings: Any) -> dict[str, str]:
    return {"package_version": __version__, "code_fingerprint": code_fingerprint(),
            "config_hash": config_hash(settings)}
