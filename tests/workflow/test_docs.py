"""The documentation cannot lie: every shell, Python and overlay block of README.md and docs/*.md
runs here (or carries a marker saying why not), the generated configuration page is current,
the site builds with warnings as errors, and the numbers the pages quote equal the pipeline's
tables.

Markers, an HTML comment on the line before a fenced block:

* ``<!-- not run: REASON -->``  the block is not run; the reason is required.
* ``<!-- run: dry -->``         every ``snakemake`` line is run with ``--dry-run`` on the shipped
  config in a private copy of the workflow (the targets exist and plan); other lines as is.
* ``<!-- run: overlay -->``     a YAML block, checked as a ``--configfile`` overlay of config.yaml.
* ``<!-- run: docs-site -->``   the block is what :func:`test_site_builds_strict` runs.

An unmarked ``bash``/``sh``/``python`` block runs as is in a private copy of the workflow (see
tests/wfcopy.py), after the YAML blocks of the same page that name a file in their first line
(``# extra.yaml``) are written there.
"""
from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
for _p in (HERE, HERE.parent):  # wfcopy lives in tests/ (or beside this file)
    if (_p / "wfcopy.py").exists() and str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
from wfcopy import ROOT, workflow_copy  # noqa: E402

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUN_LANGS = {"bash", "sh", "shell", "python", "py"}
MARKER = re.compile(r"^<!--\s*(not run|run)\s*:\s*(.*?)\s*-->$")
FENCE = re.compile(r"^(`{3,})(\S*)\s*$")
RUN_KINDS = {"dry", "overlay", "docs-site"}
BIN = Path(sys.executable).parent  # the venv's snakemake, mkdocs, python
BLOCK_TIMEOUT_S = 900


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    marker: tuple[str, str] | None  # ("not run", reason) / ("run", kind) / None

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    @property
    def filename(self) -> str | None:
        """``extra.yaml`` for a YAML block whose first line is ``# extra.yaml``."""
        first = self.text.splitlines()[0].strip() if self.text.strip() else ""
        m = re.fullmatch(r"#\s*([\w.-]+\.ya?ml)", first)
        return m.group(1) if m else None


def blocks(page: Path) -> list[Block]:
    out, lines, i = [], page.read_text().splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang, start = m.group(1), m.group(2).lower(), i
        j = i + 1
        while j < len(lines) and lines[j].strip() != fence:
            j += 1
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        mm = MARKER.match(lines[k].strip()) if k >= 0 else None
        marker = (mm.group(1), mm.group(2)) if mm else None
        out.append(Block(page, start + 1, lang, "\n".join(lines[start + 1:j]) + "\n", marker))
        i = j + 1
    return out


ALL = [b for p in PAGES for b in blocks(p)]


def of_kind(kind: str | None, langs: set[str] | None = None) -> list[Block]:
    sel = []
    for b in ALL:
        if langs is not None and b.lang not in langs:
            continue
        if kind is None and b.marker is None:
            sel.append(b)
        elif kind is not None and b.marker == ("run", kind):
            sel.append(b)
    return sel


def params(bs: list[Block]) -> list:
    return [pytest.param(b, id=b.id) for b in bs] or [pytest.param(None, id="none",
                                                                    marks=pytest.mark.skip("no such block"))]


def run_env() -> dict[str, str]:
    return {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}",
            "PYTHONDONTWRITEBYTECODE": "1"}


def private_copy(tmp_path: Path, page: Path) -> Path:
    """A copy of the workflow with the shipped config.yaml and the page's named YAML files."""
    wd = workflow_copy(tmp_path / "wf", (ROOT / "config.yaml").read_text())
    for b in blocks(page):
        if b.lang in ("yaml", "yml") and b.filename:
            (wd / b.filename).write_text(b.text)
    return wd


def missing_modules(code: str) -> list[str]:
    """``granular_wsl`` modules a Python block imports that this installation does not have."""
    names = re.findall(r"^\s*(?:from|import)\s+(granular_wsl[\w.]*)", code, flags=re.M)
    gone = []
    for n in names:
        try:
            if importlib.util.find_spec(n) is None:
                gone.append(n)
        except ModuleNotFoundError:
            gone.append(n)
    return gone


# --- every block is accounted for -----------------------------------------------------------

def test_every_runnable_block_is_run_or_marked():
    problems = []
    for b in ALL:
        if not b.lang:
            problems.append(f"{b.id}: fence without a language (write ```bash, ```python, ```text, ...)")
        if b.marker is None:
            continue
        what, arg = b.marker
        if what == "not run" and not arg:
            problems.append(f"{b.id}: 'not run' marker without a reason")
        if what == "run" and arg not in RUN_KINDS:
            problems.append(f"{b.id}: unknown marker 'run: {arg}' (known: {sorted(RUN_KINDS)})")
        if what == "run" and arg == "overlay" and b.lang not in ("yaml", "yml"):
            problems.append(f"{b.id}: 'run: overlay' on a {b.lang} block")
    assert not problems, "\n".join(problems)


def test_the_docs_have_blocks_of_every_kind():
    # guards the parser: if it stopped finding blocks, the tests below would pass vacuously
    assert of_kind(None, RUN_LANGS) and of_kind("dry") and of_kind("overlay") and of_kind("docs-site")
    assert any(b.lang == "python" and b.marker is None for b in ALL)


def test_no_reference_outside_the_repository():
    bad = [f"{p.relative_to(ROOT)}:{n}" for p in PAGES for n, line in enumerate(p.read_text().splitlines(), 1)
           if "../shared" in line or "PAPER_NOTES" in line]
    assert not bad, f"references to files outside the repository: {bad}"


def _resolves(dotted: str) -> bool:
    """``granular_wsl.a.b.name``: the longest module prefix exists and defines the rest (by its source)."""
    parts = dotted.split(".")
    for n in range(len(parts), 0, -1):
        mod = ".".join(parts[:n])
        try:
            spec = importlib.util.find_spec(mod)
        except ModuleNotFoundError:
            spec = None
        if spec is None:
            continue
        rest = parts[n:]
        if not rest:
            return True
        if spec.origin is None or not spec.origin.endswith(".py") or len(rest) > 1:
            return False
        text = Path(spec.origin).read_text()
        lazy = re.search(rf'^_LAZY = .*"{rest[0]}":', text, flags=re.M)  # a PEP 562 lazy attribute
        return lazy is not None or re.search(
            rf"^\s*(def|class)\s+{rest[0]}\b|^{rest[0]}\s*[:=]|\b{rest[0]}\b.*import|import.*\b{rest[0]}\b",
            text, flags=re.M) is not None
    return False


def test_module_names_in_the_docs_exist():
    # the API pages name the refactored layers; they are checked once those packages exist
    names = {m for p in PAGES for m in re.findall(r"granular_wsl(?:\.[A-Za-z_]\w*)+", p.read_text())}
    if importlib.util.find_spec("granular_wsl.physics") is None:
        layers = tuple(f"granular_wsl.{layer}" for layer in ("physics", "integrate", "analysis", "studies", "pipeline"))
        names = {n for n in names if not (n in layers or n.startswith(tuple(f"{x}." for x in layers)))}
    bad = sorted(n for n in names if not _resolves(n))
    assert not bad, f"the docs name modules or functions the package does not have: {bad}"


# --- the blocks run ---------------------------------------------------------------------------

@pytest.mark.parametrize("block", params(of_kind("overlay")))
def test_overlay_block_is_a_valid_config(block, tmp_path):
    wd = private_copy(tmp_path, block.page)
    overlay = wd / (block.filename or "overlay.yaml")
    overlay.write_text(block.text)
    module = "granular_wsl.pipeline.config" if importlib.util.find_spec("granular_wsl.pipeline") else "granular_wsl.config"
    r = subprocess.run([sys.executable, "-m", module, overlay.name], cwd=wd, capture_output=True, text=True,
                       timeout=120, env=run_env())
    assert r.returncode == 0, f"{block.id}: {r.stdout}{r.stderr}"


@pytest.mark.slow
@pytest.mark.parametrize("block", params(of_kind("dry")))
def test_dry_run_block_plans(block, tmp_path):
    wd = private_copy(tmp_path, block.page)
    for line in block.text.splitlines():
        cmd = line.split("#")[0].strip()
        if not cmd:
            continue
        if cmd.startswith("snakemake "):
            cmd += " --dry-run --quiet"
        r = subprocess.run(["bash", "-euo", "pipefail", "-c", cmd], cwd=wd, capture_output=True, text=True,
                           timeout=300, env=run_env())
        assert r.returncode == 0, f"{block.id}: `{cmd}` failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}"


@pytest.mark.slow
@pytest.mark.parametrize("block", params(of_kind(None, {"bash", "sh", "shell"})))
def test_shell_block_runs(block, tmp_path):
    wd = private_copy(tmp_path, block.page)
    r = subprocess.run(["bash", "-euo", "pipefail", "-c", block.text], cwd=wd, capture_output=True, text=True,
                       timeout=BLOCK_TIMEOUT_S, env=run_env())
    assert r.returncode == 0, f"{block.id} failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}"


@pytest.mark.slow
@pytest.mark.parametrize("block", params(of_kind(None, {"python", "py"})))
def test_python_block_runs(block, tmp_path):
    gone = missing_modules(block.text)
    if gone:
        pytest.skip(f"{block.id} uses the refactored package API; not installed here: {', '.join(gone)}")
    script = tmp_path / "block.py"
    script.write_text(block.text)
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                       timeout=BLOCK_TIMEOUT_S, env=run_env())
    assert r.returncode == 0, f"{block.id} failed:\n{r.stdout[-3000:]}{r.stderr[-3000:]}"


# --- generated pages and the site -------------------------------------------------------------

def test_configuration_page_is_current():
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "gen_config.py"), "--check"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_every_schema_key_is_on_the_configuration_page():
    # an independent walk: every property name in every schema file appears on the page
    import yaml

    page = (ROOT / "docs" / "configuration.md").read_text()

    def names(node, out):
        if isinstance(node, dict):
            for k, v in (node.get("properties") or {}).items():
                out.add(k)
                names(v, out)
            for v in node.values():
                if isinstance(v, (dict, list)):
                    names(v, out)
        elif isinstance(node, list):
            for v in node:
                names(v, out)
        return out

    keys: set[str] = set()
    for f in (ROOT / "workflow" / "schemas").glob("*.schema.yaml"):
        names(yaml.safe_load(f.read_text()), keys)
    absent = sorted(k for k in keys if f".{k}`" not in page and f"`{k}`" not in page)
    assert not absent, f"schema keys missing from docs/configuration.md: {absent}"


def _site_tools() -> str | None:
    for mod in ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(mod) is None:
            return mod
    return None


@pytest.mark.skipif(_site_tools() is not None,
                    reason=f"docs extra not installed ({_site_tools()} missing): pip install -e '.[docs]'")
def test_site_builds_strict(tmp_path):
    r = subprocess.run([str(BIN / "mkdocs"), "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True, timeout=600, env=run_env())
    assert r.returncode == 0, f"mkdocs build --strict failed:\n{r.stdout[-4000:]}{r.stderr[-4000:]}"
    assert (tmp_path / "site" / "index.html").exists() and (tmp_path / "site" / "api" / "index.html").exists()


def test_every_image_in_the_docs_exists():
    img = re.compile(r"!\[[^\]]*\]\(([^)]+)\)")
    missing = [f"{p.relative_to(ROOT)}: {ref}" for p in PAGES for ref in img.findall(p.read_text())
               if not (p.parent / ref).exists()]
    assert not missing, f"images not committed (python docs/copy_figures.py after a pipeline run): {missing}"


# --- the quoted numbers are the pipeline's ----------------------------------------------------

TABLES = ROOT / "results" / "tables"
needs_results = pytest.mark.skipif(not (TABLES / "wsl_peaks.csv").exists()
                                   or not (TABLES / "bloch_oscillations.csv").exists(),
                                   reason="needs results/tables/ of a pipeline run: snakemake --cores 2")


def agrees(quoted: str, value: float) -> bool:
    """``quoted`` is ``value`` rounded to the digits it shows."""
    decimals = len(quoted.split(".")[1]) if "." in quoted else 0
    return abs(float(quoted) - value) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9)


@pytest.mark.needs_results
@needs_results
def test_quoted_wsl_frequencies_are_the_pipelines():
    import pandas as pd

    t = pd.read_csv(TABLES / "wsl_peaks.csv", comment="#")
    t = t[t["scene"] == "chirp"].set_index(["source", "label"])
    row = re.compile(r"^\| (WSL\d) \| [\d.]+ kHz \| ([\d.]+) Hz \| ([\d.]+) ± ([\d.]+) Hz \|", re.M)
    checked = 0
    for page in (ROOT / "README.md", ROOT / "docs" / "index.md", ROOT / "docs" / "results.md"):
        for label, eig, psd, unc in row.findall(page.read_text()):
            assert agrees(eig, t.loc[("eigen", label), "freq_hz"]), (page.name, label, eig)
            assert agrees(psd, t.loc[("psd", label), "freq_hz"]), (page.name, label, psd)
            assert agrees(unc, t.loc[("psd", label), "freq_uncertainty_hz"]), (page.name, label, unc)
            checked += 1
    assert checked >= 9  # three WSLs on each of the three pages


@pytest.mark.needs_results
@needs_results
def test_quoted_bloch_periods_are_the_pipelines():
    import pandas as pd

    t = pd.read_csv(TABLES / "bloch_oscillations.csv", comment="#").set_index("scene")
    ms = lambda scene, col: 1e3 * float(t.loc[scene, col])  # noqa: E731
    # the Fig. 5 table on the results page: one row per bloch scene
    row = re.compile(r"^\| (bo_\w+) \| [^|]+ \| (\d+)–(\d+) / \d+–\d+ \| ([\d.]+) ± ([\d.]+) ms \| ([\d.]+) ms \|", re.M)
    rows = row.findall((ROOT / "docs" / "results.md").read_text())
    assert len(rows) == len(t), f"results.md lists {len(rows)} bloch scenes, the table has {len(t)}"
    for scene, first, last, period, unc, eig in rows:
        assert (int(first), int(last)) == (t.loc[scene, "loc_first_particle"], t.loc[scene, "loc_last_particle"]), scene
        assert agrees(period, ms(scene, "bo_period_s")), (scene, period)
        assert agrees(unc, ms(scene, "bo_period_uncertainty_s")), (scene, unc)
        assert agrees(eig, ms(scene, "bo_period_eigen_s")), (scene, eig)
    # the headline pairs on README and the home page: linear first, then quadratic
    pair = re.compile(r"([\d.]+) ± ([\d.]+) ms")
    for page in (ROOT / "README.md", ROOT / "docs" / "index.md"):
        found = pair.findall(page.read_text())
        assert len(found) == 2, (page.name, found)
        for (period, unc), scene in zip(found, ("bo_linear", "bo_quadratic")):
            assert agrees(period, ms(scene, "bo_period_s")) and agrees(unc, ms(scene, "bo_period_uncertainty_s")), \
                (page.name, scene, period, unc)


def _figures_missing() -> list[str]:
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        from copy_figures import SOURCE, referenced
    finally:
        sys.path.pop(0)
    return [n for n in referenced() if not (SOURCE / n).exists()]


@pytest.mark.needs_results
@pytest.mark.skipif(bool(_figures_missing()), reason="needs results/figures/ of a full pipeline run: snakemake --cores 2")
def test_figure_copies_are_current():
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "copy_figures.py"), "--check"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.needs_results
@needs_results
def test_quoted_angle_sensitivity_is_the_pipelines():
    import pandas as pd

    t = pd.read_csv(TABLES / "sensitivities_paper.csv", comment="#")
    t = t[(t["quantity"] == "WSL1_freq_hz") & (t["parameter"] == "angle_deg")].set_index("contact")
    quoted = re.search(r"WSL1 depends almost only\s+on contact (\d+) \(the [\d.]+° contact, −(\d+) Hz per degree\)",
                       (ROOT / "README.md").read_text())
    assert quoted, "README no longer quotes the dominant contact of WSL1"
    contact, hz = int(quoted.group(1)), quoted.group(2)
    assert int(t["derivative"].abs().idxmax()) == contact
    assert agrees(hz, -float(t.loc[contact, "derivative"]))
