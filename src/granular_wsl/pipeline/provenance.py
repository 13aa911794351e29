"""What made an output: package version, a fingerprint of the code a job runs and a stable hash
of its settings.

The code fingerprint of a job covers exactly the package modules its script imports, directly or
through other modules (its import closure, found by an ``ast`` walk of the package): the workflow
passes it to every rule as a param, so Snakemake's params rerun trigger reruns a job when, and
only when, code it runs changed. Each module enters by its syntax tree, so comments and
formatting rerun nothing; a module that imports by name at run time (``importlib``) brings in its
whole subpackage. Parsing the package costs ~0.3 s, so what each file imports is cached by the
file's sha256 in ``granular_wsl/__pycache__`` (a read-only install parses every time).
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from .. import __version__

PACKAGE = "granular_wsl"
_ROOT = Path(__file__).resolve().parent.parent
_CACHE_NAME = "granular-wsl-imports.json"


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
    figure metadata). Reruns follow :func:`script_fingerprints`, not this. ``root``: another
    package directory (tests)."""
    root = _ROOT if root is None else Path(root)
    h = hashlib.sha256()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()[:16]


# ------------------------------------------------------------------------------ import closure
@dataclass(frozen=True)
class ModuleInfo:
    """What one source file imports. ``imports``: the dotted names it loads when imported (each
    name after ``from X import`` counts as a possible submodule); ``bound``: those of them bound as
    module objects; ``lazy``: for each function that imports by a computed name
    (``importlib.import_module(f"...{x}")``), the dotted names its string constants could complete
    it to; ``refs``: the identifiers it uses (names and attributes), which trigger another module's
    lazy function; ``defined``: its module-level names; ``tree_sha``: sha256 of its syntax tree."""

    imports: tuple[str, ...]
    bound: tuple[str, ...]
    lazy: tuple[tuple[str, tuple[str, ...]], ...]
    refs: tuple[str, ...]
    defined: tuple[str, ...]
    tree_sha: str


def _module_name(root: Path, path: Path) -> str:
    parts = (root.name, *path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_computed_import(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call) or not node.args or isinstance(node.args[0], ast.Constant):
        return False
    f = node.func
    return (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")) in ("import_module", "__import__")


def _parse(source: bytes, name: str, is_package: bool, top: str = PACKAGE) -> ModuleInfo:
    """What the source of module ``name`` imports from the package ``top``."""
    tree = ast.parse(source)
    package = name if is_package else name.rpartition(".")[0]
    imports: set[str] = set()
    bound: set[str] = set()
    refs: set[str] = set()
    strings = {f"{package}.{c.value}" for c in ast.walk(tree) if isinstance(c, ast.Constant)
               and isinstance(c.value, str) and c.value.isidentifier()}
    lazy: dict[str, set[str]] = {}

    def visit(node: ast.AST, function: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            inner = child.name if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) else function
            if isinstance(child, ast.Import):
                imports.update(a.name for a in child.names)
                bound.update(a.name for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[:len(package.split(".")) - child.level + 1]
                    target = ".".join([*base, *([child.module] if child.module else [])])
                else:
                    target = child.module or ""
                imports.add(target)
                names = {f"{target}.{a.name}" for a in child.names}
                imports.update(names)
                bound.update(names)
            elif _is_computed_import(child):
                if function is None:  # at import time: whatever the module's strings name
                    imports.update(strings)
                else:
                    lazy.setdefault(function, set()).update(strings)
            elif isinstance(child, ast.Attribute):
                refs.add(child.attr)
            elif isinstance(child, ast.Name):
                refs.add(child.id)
            visit(child, inner)

    visit(tree, None)
    defined = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            defined.add(node.name)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            defined.update((a.asname or a.name).split(".")[0] for a in node.names)
        else:
            defined.update(n.id for n in ast.walk(node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store))

    def ours(names: set[str]) -> tuple[str, ...]:
        return tuple(sorted(n for n in names if n == top or n.startswith(top + ".")))

    return ModuleInfo(ours(imports), ours(bound), tuple((f, ours(t)) for f, t in sorted(lazy.items())),
                      tuple(sorted(refs)), tuple(sorted(defined)),
                      hashlib.sha256(ast.dump(tree).encode()).hexdigest())


class _Cache:
    """{sha256 of a file's bytes: ModuleInfo}, kept in ``<root>/__pycache__`` between runs."""

    def __init__(self, root: Path) -> None:
        self.path = root / "__pycache__" / _CACHE_NAME
        try:
            self.data: dict[str, list[Any]] = json.loads(self.path.read_text())
        except (OSError, ValueError):
            self.data = {}
        self.used: dict[str, list[Any]] = {}

    def info(self, source: bytes, name: str, is_package: bool, top: str | None = None) -> ModuleInfo:
        top = name.split(".")[0] if top is None else top
        key = hashlib.sha256(b"\0".join([source, name.encode(), top.encode()])).hexdigest()
        entry = self.data.get(key)
        if entry is None:
            m = _parse(source, name, is_package, top)
            entry = [m.imports, m.bound, m.lazy, m.refs, m.defined, m.tree_sha]
        self.used[key] = entry
        imports, bound, lazy, refs, defined, sha = entry
        return ModuleInfo(tuple(imports), tuple(bound), tuple((f, tuple(t)) for f, t in lazy), tuple(refs),
                          tuple(defined), str(sha))

    def save(self) -> None:
        if self.used == self.data:
            return
        try:
            self.path.parent.mkdir(exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{_CACHE_NAME}.", dir=self.path.parent)
            with os.fdopen(fd, "w") as f:
                json.dump(self.used, f, sort_keys=True)
            os.chmod(tmp, 0o644)
            os.replace(tmp, self.path)
        except OSError:  # read-only install: parse again next time
            pass


def _graph(root: Path, cache: _Cache) -> dict[str, ModuleInfo]:
    graph = {}
    for f in sorted(root.rglob("*.py")):
        if "__pycache__" not in f.parts:
            name = _module_name(root, f)
            graph[name] = cache.info(f.read_bytes(), name, f.name == "__init__.py")
    return graph


def import_graph(root: Path | None = None) -> dict[str, ModuleInfo]:
    """{dotted module name: ModuleInfo} of every module of the package under ``root`` (default:
    this installation of granular_wsl)."""
    root = _ROOT if root is None else Path(root)
    cache = _Cache(root)
    graph = _graph(root, cache)
    cache.save()
    return graph


def _static_closure(names: Iterable[str], graph: Mapping[str, ModuleInfo], seen: set[str]) -> None:
    """Add to ``seen`` the modules importing ``names`` runs: each named module, the packages
    containing it (their ``__init__`` runs first) and, recursively, what those import."""
    todo = list(names)
    while todo:
        parts = todo.pop().split(".")
        for k in range(1, len(parts) + 1):
            mod = ".".join(parts[:k])
            if mod in graph and mod not in seen:
                seen.add(mod)
                todo.extend(graph[mod].imports)


def _triggered(mod: str, function: str, users: list[ModuleInfo], graph: Mapping[str, ModuleInfo]) -> bool:
    """Whether code in ``users`` may call ``function`` of ``mod``, which imports by a computed name.
    A package's ``__getattr__`` (PEP 562 lazy attributes) runs for an importer that binds the
    package itself or takes from it a name the package does not define; any other function, for
    a user that names it."""
    if function != "__getattr__":
        return any(function in u.refs for u in users)
    defined = set(graph[mod].defined)
    for u in users:
        for b in u.bound:
            if b == mod or (b.startswith(mod + ".") and b.count(".") == mod.count(".") + 1
                            and b not in graph and b.rpartition(".")[2] not in defined):
                return True
    return False


def import_closure(imports: Iterable[str], graph: Mapping[str, ModuleInfo],
                   users: Iterable[ModuleInfo] = ()) -> list[str]:
    """Every module of ``graph`` that importing ``imports`` loads (:func:`_static_closure`) and the
    modules a lazy import among them loads once code in the closure (or in ``users``, e.g. the
    script itself) may trigger it (:func:`_triggered`). Sorted."""
    extra = list(users)
    seen: set[str] = set()
    _static_closure(imports, graph, seen)
    done: set[tuple[str, str]] = set()
    while True:
        infos = [graph[m] for m in seen] + extra
        new = [(m, f, targets) for m in sorted(seen) for f, targets in graph[m].lazy
               if (m, f) not in done and _triggered(m, f, infos, graph)]
        if not new:
            return sorted(seen)
        for m, f, targets in new:
            done.add((m, f))
            _static_closure(targets, graph, seen)


def _fingerprint(own: ModuleInfo, graph: Mapping[str, ModuleInfo]) -> str:
    h = hashlib.sha256(own.tree_sha.encode())
    for mod in import_closure(own.imports, graph, [own]):
        h.update(b"\0" + mod.encode() + b"\0" + graph[mod].tree_sha.encode())
    return h.hexdigest()[:16]


def modules_fingerprint(modules: Iterable[str], root: Path | None = None) -> str:
    """sha256 (16 hex digits) of the syntax trees of ``modules`` (dotted names) and of every module
    of their import closure: e.g. of the integrators every job that integrates runs."""
    root = _ROOT if root is None else Path(root)
    cache = _Cache(root)
    graph = _graph(root, cache)
    cache.save()
    return _fingerprint(ModuleInfo(tuple(modules), (), (), (), (), ""), graph)


def script_fingerprints(scripts: str | os.PathLike[str], root: Path | None = None) -> dict[str, str]:
    """{script stem: fingerprint} of every ``*.py`` in the folder ``scripts``: sha256 (16 hex
    digits) of the script's syntax tree and of those of every package module its import closure
    loads (:func:`import_closure`). One parse of the package (cached, see the module docstring)."""
    root = _ROOT if root is None else Path(root)
    cache = _Cache(root)
    graph = _graph(root, cache)
    out = {p.stem: _fingerprint(cache.info(p.read_bytes(), f"__script__.{p.stem}", False, root.name), graph)
           for p in sorted(Path(scripts).glob("*.py"))}
    cache.save()
    return out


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
