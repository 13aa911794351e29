"""The code a workflow job runs: the import closure of its script, found by an ``ast`` walk of the
package, and its fingerprint.

The workflow passes each script's fingerprint to its rules as their first param
(``code=CODE["<script>"]``, ``workflow/rules/common.smk``), so Snakemake's params rerun trigger
reruns a job when, and only when, code it runs changed. Each module enters by its syntax tree, so
comments and formatting rerun nothing. A function importing by a computed name
(``importlib.import_module(f"...{x}")``, as the integrators' registry does) brings in the sibling
modules its module's strings name, for the code that calls it (:func:`import_closure`). Parsing
the package costs ~0.3 s, so what each file imports, and the answers for a state of the sources,
are cached by sha256 in ``granular_wsl/__pycache__`` (a read-only install parses every time).
Only Snakemake's own process imports this module, no job.
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

PACKAGE = "granular_wsl"
_ROOT = Path(__file__).resolve().parent.parent
_CACHE_NAME = "granular-wsl-imports.json"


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
    """{sha256 of a file's bytes: ModuleInfo}, kept in ``<root>/__pycache__`` between runs: one per
    package root and process (:func:`_cache_of`); each save keeps what this process used."""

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
        self.data = dict(self.used)  # what this process used: the current sources' entries
        try:
            self.path.parent.mkdir(exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{_CACHE_NAME}.", dir=self.path.parent)
            with os.fdopen(fd, "w") as f:
                json.dump(self.used, f, sort_keys=True)
            os.chmod(tmp, 0o644)
            os.replace(tmp, self.path)
        except OSError:  # read-only install: parse again next time
            pass


_CACHES: dict[Path, _Cache] = {}


def _cache_of(root: Path) -> _Cache:
    if root not in _CACHES:
        _CACHES[root] = _Cache(root)
    return _CACHES[root]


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
    cache = _cache_of(root)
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
    root, modules = (_ROOT if root is None else Path(root)), tuple(modules)
    return _answer(root, "modules:" + ",".join(modules), {},
                   lambda cache, graph: _fingerprint(ModuleInfo(modules, (), (), (), (), ""), graph))


def script_fingerprints(scripts: str | os.PathLike[str], root: Path | None = None) -> dict[str, str]:
    """{script stem: fingerprint} of every ``*.py`` in the folder ``scripts``: sha256 (16 hex
    digits) of the script's syntax tree and of those of every package module its import closure
    loads (:func:`import_closure`). One parse of the package (cached, see the module docstring)."""
    root = _ROOT if root is None else Path(root)
    sources = {p: p.read_bytes() for p in sorted(Path(scripts).glob("*.py"))}

    def compute(cache: _Cache, graph: dict[str, ModuleInfo]) -> dict[str, str]:
        return {p.stem: _fingerprint(cache.info(b, f"__script__.{p.stem}", False, root.name), graph)
                for p, b in sources.items()}

    return _answer(root, "scripts", sources, compute)


def _answer(root: Path, what: str, extra: Mapping[Path, bytes], compute: Any) -> Any:
    """``compute(cache, graph)``, or its cached value for this state of the package and of the
    files ``extra`` (a no-op Snakemake start then reads the sources, hashes them and stops)."""
    cache = _cache_of(root)
    package = {f: f.read_bytes() for f in sorted(root.rglob("*.py")) if "__pycache__" not in f.parts}
    state = hashlib.sha256(b"".join(hashlib.sha256(str(f).encode() + b"\0" + b).digest()
                                    for f, b in (*extra.items(), *package.items()))).hexdigest()
    key = f"answer:{what}:{state}"
    if key in cache.data:  # keep every entry but other states' answers for the next change
        cache.used.update({k: v for k, v in cache.data.items() if not k.startswith(f"answer:{what}:")})
        cache.used[key] = cache.data[key]
        cache.save()
        return cache.data[key]
    graph = {_module_name(root, f): cache.info(b, _module_name(root, f), f.name == "__init__.py")
             for f, b in package.items()}
    cache.used[key] = compute(cache, graph)
    cache.save()
    return cache.used[key]
