"""`snakemake --lint` passes and `snakefmt --check` approves the Snakefile and every rule file (as the
Snakemake workflow catalog asks); every rule has log:, benchmark: and a conda: environment that
exists and matches the package's dependencies (so `--sdm conda` can run it)."""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml
from wfcopy import ROOT, snakemake, workflow_copy

RULE_FILES = sorted((ROOT / "workflow" / "rules").glob("*.smk"))


def _rule_blocks() -> list[tuple[Path, str, str]]:
    """(file, rule name, body) of every rule in workflow/rules/ (rule `all` lives in the Snakefile)."""
    out = []
    for f in RULE_FILES:
        text = f.read_text()
        starts = [(m.start(), m.group(1)) for m in re.finditer(r"^rule (\w+):", text, re.M)]
        for i, (pos, name) in enumerate(starts):
            end = starts[i + 1][0] if i + 1 < len(starts) else len(text)
            body = re.split(r"\n(?=\S)", text[pos:end].split("\n", 1)[1])[0]  # up to the next top-level line
            out.append((f, name, body))
    return out


@pytest.mark.slow
def test_snakemake_lint_passes(tmp_path):
    wd = workflow_copy(tmp_path / "wf", (ROOT / "config.yaml").read_text())
    proc = snakemake(wd, "--lint", timeout=120)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "Lints for" not in out, out[-4000:]


def test_snakefmt_check_passes():
    """Formatted as `snakefmt` would (its settings: [tool.snakefmt] in pyproject.toml); the fix is
    `snakefmt Snakefile workflow/rules/`."""
    exe = shutil.which("snakefmt", path=str(Path(sys.executable).parent)) or shutil.which("snakefmt")
    assert exe, "snakefmt is missing: pip install -e '.[test]'"
    files = [ROOT / "Snakefile", *RULE_FILES]
    proc = subprocess.run([exe, "--check", "--config", str(ROOT / "pyproject.toml"), *map(str, files)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]


def test_every_rule_has_log_benchmark_conda():
    blocks = _rule_blocks()
    assert len(blocks) >= 10
    for f, name, body in blocks:
        for directive in ("log:", "benchmark:", "conda:"):
            assert re.search(rf"^\s+{directive}", body, re.M), f"{f.name}: rule {name} has no {directive}"
        bench = re.search(r"^\s+benchmark:\s*\n\s+f?\"([^\"]+)\"", body, re.M)
        assert bench and bench.group(1).startswith("results/benchmarks/rules/"), f"{f.name}: rule {name}"


def test_conda_environments_exist_and_match_the_package():
    envs = set()
    for f, name, body in _rule_blocks():
        m = re.search(r"^\s+conda:\s*\n\s+\"([^\"]+)\"", body, re.M)
        assert m, f"{f.name}: rule {name}: conda: should name an env file"
        env = (f.parent / m.group(1)).resolve()
        assert env.is_file(), f"{f.name}: rule {name}: {env} missing"
        envs.add(env)
    with open(ROOT / "pyproject.toml", "rb") as fh:
        deps = tomllib.load(fh)["project"]["dependencies"]
    names = {re.split(r"[<>=!~ \[]", d)[0].lower() for d in deps}
    for env in envs:
        spec = yaml.safe_load(env.read_text())
        assert "conda-forge" in spec["channels"]
        conda = [d for d in spec["dependencies"] if isinstance(d, str)]
        conda_names = {re.split(r"[<>=!~ ]", d)[0].lower() for d in conda}
        pip = next(d["pip"] for d in spec["dependencies"] if isinstance(d, dict))
        py = next(d for d in conda if d.startswith("python"))
        assert py.split("=")[-1] == "3.11"  # the venv's minor version: Snakemake's script preamble needs it
        # Every runtime dependency from conda-forge, except snakemake itself (pip brings it with the package).
        assert names - {"snakemake"} <= conda_names, names - conda_names
        # `-e ../..` is resolved by conda from the env file's copy in <workdir>/.snakemake/conda/:
        # that is the working directory, i.e. the repository root the workflow runs in.
        assert "-e ../.." in pip
        # so `../..` is the workdir, and the workdir must hold the installable package itself
        with open(ROOT / "pyproject.toml", "rb") as fh:
            assert tomllib.load(fh)["project"]["name"] == "granular-wsl"
        assert (ROOT / "src" / "granular_wsl" / "__init__.py").is_file()
