"""The package's shape: layers import downward only, no import cycle, no reach into another
layer's private names, no package import hidden in a function, nothing done on import."""
from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

from granular_wsl.pipeline.provenance import LAYERS

PKG = Path(__file__).resolve().parents[2] / "src" / "granular_wsl"


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PKG.rglob("*.py")):
        rel = f.relative_to(PKG).with_suffix("")
        parts = ("granular_wsl", *rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, list[str], bool, int]]:
    """(imported module, names, inside a function?, line) of every granular_wsl import."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[:len(base) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                if target.startswith("granular_wsl"):
                    found.append((target, [a.name for a in child.names], in_function, child.lineno))
            elif isinstance(child, ast.Import):
                for a in child.names:
                    if a.name.startswith("granular_wsl"):
                        found.append((a.name, [], in_function, child.lineno))
            visit(child, inner)

    visit(tree, False)
    return found


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def test_every_module_lives_in_a_layer():
    loose = [m for m in MODULES if m != "granular_wsl" and _layer(m) is None]
    assert not loose, f"modules outside the layers {LAYERS}: {loose}"
    assert {p.name for p in PKG.iterdir() if p.is_dir() and p.name != "__pycache__"} == set(LAYERS)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_go_down_only(module):
    own = _layer(module)
    for target, names, in_function, line in _imports(module, MODULES[module]):
        other = _layer(target)
        where = f"{MODULES[module].relative_to(PKG)}:{line}"
        if other is None:  # granular_wsl itself: only its version
            assert target == "granular_wsl" and names == ["__version__"], f"{where} imports {target} {names}"
            continue
        assert LAYERS.index(other) <= LAYERS.index(own), f"{where}: layer {own} imports the higher layer {other}"
        if other != own:
            private = [n for n in names if n.startswith("_")]
            assert not private, f"{where}: uses private names {private} of layer {other}"
        assert not in_function, f"{where}: imports {target} inside a function (imports belong at the top)"


def test_no_import_cycle():
    graph = {m: set() for m in MODULES}
    for m, path in MODULES.items():
        for target, names, in_function, _ in _imports(m, path):
            if in_function:
                continue
            for cand in [f"{target}.{n}" for n in names] + [target]:
                if cand in MODULES and cand != m:
                    graph[m].add(cand)
                    break
    # a package's __init__ importing its own submodules is not a cycle through them
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if n.startswith(m + ".") and MODULES[m].name == "__init__.py":
                continue
            if state.get(n) == 1:
                cycle = stack[stack.index(n):] + [n]
                if not any(MODULES[c].name == "__init__.py" and d.startswith(c + ".") for c, d in zip(cycle, cycle[1:])):
                    raise AssertionError("import cycle: " + " -> ".join(cycle))
            elif n not in state:
                dfs(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            dfs(m)


def test_importing_the_package_does_nothing():
    # no compiler loaded, no file touched: the version is all `import granular_wsl` reads
    code = ("import sys, granular_wsl, granular_wsl.physics, granular_wsl.pipeline.io, granular_wsl.integrate;"
            "print(sorted(m for m in ('numba', 'matplotlib', 'granular_wsl.integrate.compiled') if m in sys.modules))")
    before = {p: p.stat().st_mtime_ns for p in PKG.rglob("*") if p.is_file()}
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env).stdout
    assert out.strip() == "[]", f"importing the data layers loaded {out.strip()}"
    after = {p: p.stat().st_mtime_ns for p in PKG.rglob("*") if p.is_file()}
    assert {p for p in after if before.get(p) != after[p]} == set()


# Every job of the pipeline is a fresh Python process: what a module imports at the top, every job
# pays (scipy.signal alone pulls in scipy.stats, ~0.5 s). SciPy's submodules are reached as
# attributes of `scipy`, which loads them on first use.
HEAVY = ("scipy.signal", "scipy.stats", "scipy.optimize", "scipy.interpolate", "scipy.ndimage", "scipy.integrate",
         "numba", "matplotlib")


@pytest.mark.parametrize("module, allowed", [
    ("granular_wsl.physics", ()),
    ("granular_wsl.analysis", ()),
    ("granular_wsl.pipeline.io", ()),
    ("granular_wsl.integrate", ()),
    # the front door and its compiled kernels: numba, not SciPy's tableau module (scipy.integrate, ~1 s)
    ("granular_wsl.integrate.ivp", ("numba",)),
    ("granular_wsl.pipeline.config", ()),  # what the Snakefile imports: every snakemake call pays it
])
def test_data_layers_load_no_heavy_library(module, allowed):
    code = f"import sys, {module}; print(sorted(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert set(ast.literal_eval(out.strip())) <= set(allowed), f"importing {module} loaded {out.strip()}"
