"""What the documentation names exists: every benchmark and every developer tool of tools/
imports (its work runs only under ``__main__``), every ``granular_wsl.*`` name of README.md and docs/*.md imports (a module, or a
module and an attribute of it), and every repository path or rule file that README.md,
docs/*.md and the comments of the Snakefile and workflow/rules/*.smk name is a file or folder
of the repository (``<x>`` / ``{x}`` placeholders and ``*`` match anything, ``{a,b}`` expands),
and every ``results/`` path of the pages is an output path the rule files spell (a run's outputs
are not in the repository)."""
from __future__ import annotations

import ast
import importlib
import importlib.util
import itertools
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RULE_FILES = [ROOT / "Snakefile", *sorted((ROOT / "workflow" / "rules").glob("*.smk"))]
BENCHMARKS = sorted((ROOT / "benchmarks").glob("*.py"))
TOOLS = sorted((ROOT / "tools").glob("*.py"))  # outside the package: not part of any code fingerprint
LAYERS = ("physics", "integrate", "analysis", "studies", "plotting", "pipeline")


def _texts() -> list[tuple[str, str]]:
    """(where, text) of every page, and of every comment line of the Snakefile and rule files."""
    out = [(str(p.relative_to(ROOT)), p.read_text()) for p in PAGES]
    for f in RULE_FILES:
        for n, line in enumerate(f.read_text().splitlines(), 1):
            if "#" in line:
                out.append((f"{f.relative_to(ROOT)}:{n}", line[line.index("#"):]))
    return out


def _where(pattern: str) -> dict[str, list[str]]:
    """Each match of ``pattern`` (its first group, else the whole match) -> where it occurs."""
    found: dict[str, list[str]] = {}
    for where, text in _texts():
        for m in re.finditer(pattern, text, flags=re.M):
            found.setdefault(m.group(1) if m.groups() else m.group(0), []).append(where)
    return found


def _expand(path: str) -> list[str]:
    """``a/{x,y}.py`` -> ``a/x.py``, ``a/y.py``; ``<x>``, ``{x}`` -> ``*`` (glob patterns)."""
    parts = re.split(r"(\{[^{}]*,[^{}]*\})", path)
    choices = [p[1:-1].split(",") if p.startswith("{") else [p] for p in parts]
    return [re.sub(r"<[^<>]+>|\{[^{}]*\}", "*", "".join(c)) for c in itertools.product(*choices)]


def _exists(pattern: str, base: Path = ROOT) -> bool:
    return any(next(base.glob(p), None) is not None if "*" in p else (base / p).exists() for p in _expand(pattern))


# ------------------------------------------------------------------------------------ benchmarks
def test_there_are_benchmarks_and_tools():
    assert len(BENCHMARKS) >= 5 and (ROOT / "benchmarks" / "harness.py") in BENCHMARKS
    assert {"cost_model.py", "dop853_codegen.py"} <= {p.name for p in TOOLS}


@pytest.mark.parametrize("path", BENCHMARKS + TOOLS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_benchmark_imports_and_runs_only_as_main(path, monkeypatch, capsys):
    """The module imports, without printing (a benchmark that reports on import measures on
    import), and holds no module-level statement but imports, definitions, assignments, set-up
    calls (``os.environ.setdefault``, ``sys.path.insert``) and ``if __name__ == "__main__"``."""
    tree = ast.parse(path.read_text())
    for node in tree.body:
        where = f"{path.name}:{node.lineno}: {ast.unparse(node).splitlines()[0][:80]}"
        if isinstance(node, ast.If):
            assert ast.unparse(node.test) == "__name__ == '__main__'", where
        elif isinstance(node, ast.Expr):
            assert isinstance(node.value, ast.Constant) or ast.unparse(node.value).startswith(
                ("os.environ.setdefault(", "sys.path.insert(")), f"{where} runs on import; put it in main()"
        else:
            assert isinstance(node, (ast.Import, ast.ImportFrom, ast.FunctionDef, ast.ClassDef, ast.Assign,
                                     ast.AnnAssign)), f"{where}: a {type(node).__name__} at module level"
    monkeypatch.syspath_prepend(str(path.parent))  # the benchmarks import each other (paper, harness)
    name = f"_{path.parent.name}_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, name, module)
    spec.loader.exec_module(module)
    out = capsys.readouterr().out
    assert not out, f"{path.name} prints on import:\n{out[:500]}"


# ------------------------------------------------------------------------------- module names
def test_every_module_name_the_docs_cite_imports():
    names = _where(r"\bgranular_wsl(?:\.[A-Za-z_]\w*)+")
    assert len(names) >= 20
    bad = []
    for dotted, where in sorted(names.items()):
        parts = dotted.split(".")
        for n in range(len(parts), 0, -1):  # the longest prefix that is a module, then attributes
            mod = ".".join(parts[:n])
            try:
                if importlib.util.find_spec(mod) is not None:
                    break
            except ModuleNotFoundError:  # a prefix is a module, not a package
                continue
        obj = importlib.import_module(mod)
        for attr in parts[n:]:
            if not hasattr(obj, attr):
                bad.append(f"{dotted} ({where[0]}): {mod} has no {'.'.join(parts[n:])}")
                break
            obj = getattr(obj, attr)
    assert not bad, "the docs cite names the package does not have:\n" + "\n".join(bad)


# ---------------------------------------------------------------------------------- file paths
def test_every_repository_path_the_docs_and_rule_headers_name_exists():
    paths = _where(r"(?<![\w/.\-])((?:workflow|benchmarks|tools|src|tests|docs|data_ref|profiles)/[\w./<>{}*,\-]*[\w*>}])")
    assert len(paths) >= 50
    bad = [f"{p} ({', '.join(w[:3])})" for p, w in sorted(paths.items()) if not _exists(p.rstrip("."))]
    assert not bad, "the docs name paths that do not exist:\n" + "\n".join(bad)


def test_every_package_module_path_the_docs_name_exists():
    """``studies/tolerance.py`` and the like: a module of a layer of the package."""
    paths = _where(rf"(?<![\w/.\-])((?:{'|'.join(LAYERS)})/[\w/]+\.py)\b")
    bad = [f"{p} ({', '.join(w[:3])})" for p, w in sorted(paths.items())
           if not (ROOT / "src" / "granular_wsl" / p).is_file()]
    assert not bad, "the docs name modules that do not exist:\n" + "\n".join(bad)


def test_every_rule_file_the_docs_and_rule_headers_name_exists():
    names = _where(r"(?<![\w/.\-])([\w*]+\.smk)\b")
    assert "common.smk" in names
    bad = [f"{n} ({', '.join(w[:3])})" for n, w in sorted(names.items())
           if not _exists(n, ROOT / "workflow" / "rules")]
    assert not bad, "the docs and rule files name rule files that do not exist:\n" + "\n".join(bad)


def test_every_script_and_bare_file_name_exists():
    """``scripts/psd.py`` (workflow/scripts) and bare ``name.py`` file names: some file of the repository."""
    scripts = _where(r"(?<![\w/.\-])scripts/([\w]+\.py)\b")
    bad = [f"scripts/{s}" for s in scripts if not (ROOT / "workflow" / "scripts" / s).is_file()]
    known = {p.name for p in ROOT.rglob("*.py") if ".venv" not in p.parts and ".snakemake" not in p.parts}
    bare = _where(r"(?<![\w/.\-])(\w+\.py)\b")
    bad += [f"{b} ({', '.join(w[:3])})" for b, w in sorted(bare.items()) if b not in known]
    assert not bad, "the docs name files that do not exist:\n" + "\n".join(bad)


def _output_patterns() -> tuple[list[re.Pattern[str]], set[str]]:
    """The ``results/...`` string literals of the Snakefile, the rule files and the benchmarks, as
    regexes (a ``{wildcard}`` or f-string field matches anything), and as text."""
    text = "\n".join(f.read_text() for f in [*RULE_FILES, *BENCHMARKS])
    # not the generic ones (f"results/{f}", f"results/figures/{f}.{ext}" over a list of names), which
    # would match any name: one or two levels deep, their last part all fields and dots
    literals = {lit for lit in re.findall(r"""["'](results/[^"']*)["']""", text)
                if lit.count("/") > 2 or re.search(r"\w", re.sub(r"\{[^{}]*\}", "", lit.rsplit("/", 1)[-1]))}
    patterns = [re.compile("".join(".+" if part.startswith("{") else re.escape(part)
                                   for part in re.split(r"(\{[^{}]*\})", lit)) + "(/.*)?$") for lit in literals]
    return patterns, literals


def test_every_results_path_the_docs_name_is_an_output():
    """Written by a rule (or a benchmark): the path matches an output path they spell, or is a
    folder of one; a ``*`` glob's fixed start is the start of one."""
    patterns, literals = _output_patterns()
    assert len(literals) >= 50
    paths = {p: w for p, w in _where(r"(?<![\w/.\-])(results/[\w./<>{}*,~\-]*[\w*>}/])").items()
             if ":" not in w[0] and p.count("{") == p.count("}")}  # the pages; not a brace cut by a line end
    assert len(paths) >= 30
    bad = []
    for p, where in sorted(paths.items()):
        for sample in _expand(p):
            if "*" in sample:
                ok = any(lit.startswith(sample.split("*")[0]) for lit in literals)
            else:
                ok = any(r.match(sample) for r in patterns) or any(lit.startswith(sample.rstrip("/")) for lit in literals)
            if not ok:
                bad.append(f"{p} ({', '.join(where[:3])})")
                break
    assert not bad, "the docs name results/ paths that neither a rule nor a benchmark writes:\n" + "\n".join(bad)
