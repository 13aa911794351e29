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

import functools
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
from wfcopy import ROOT, background, scratch, start_early, workflow_copy  # noqa: E402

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


# (every granular_wsl name the pages cite imports: tests/unit/test_references.py)


# --- the blocks run ---------------------------------------------------------------------------

@pytest.mark.parametrize("block", params(of_kind("overlay")))
def test_overlay_block_is_a_valid_config(block, tmp_path):
    wd = private_copy(tmp_path, block.page)
    overlay = wd / (block.filename or "overlay.yaml")
    overlay.write_text(block.text)
    r = subprocess.run([sys.executable, "-m", "granular_wsl.pipeline.config", overlay.name], cwd=wd, capture_output=True, text=True,
                       timeout=120, env=run_env())
    assert r.returncode == 0, f"{block.id}: {r.stdout}{r.stderr}"


def _script(block: Block) -> str:
    """The bash script a block runs: as written, or for ``run: dry`` every ``snakemake`` line
    with ``--dry-run --quiet``."""
    if block.marker != ("run", "dry"):
        return block.text
    lines = []
    for line in block.text.splitlines():
        cmd = line.split("#")[0].strip()
        if cmd:
            lines.append(cmd + (" --dry-run --quiet" if cmd.startswith("snakemake ") else ""))
    return "\n".join(lines) + "\n"


@functools.lru_cache(maxsize=None)
def _block_run(block: Block):
    """The block's script in a private copy, started when collection ends (tests/conftest.py)."""
    wd = private_copy(scratch("granular-wsl-docs-block-"), block.page)
    return background(wd, ["bash", "-euo", "pipefail", "-c", _script(block)], BLOCK_TIMEOUT_S, command=(),
                      env=run_env(), label=f"docs block {block.id}").start()


start_early("block_run", lambda items: [_block_run(i.callspec.params["block"]) for i in items
                                        if i.callspec.params.get("block") is not None], with_items=True)


@pytest.fixture
def block_run(block):
    return _block_run(block)


@pytest.mark.slow
@pytest.mark.parametrize("block", params(of_kind("dry")))
def test_dry_run_block_plans(block, block_run):
    r = block_run.result()
    assert r.returncode == 0, f"{block.id}: failed:\n{r.stdout[-6000:]}"


@pytest.mark.slow
@pytest.mark.parametrize("block", params(of_kind(None, {"bash", "sh", "shell"})))
def test_shell_block_runs(block, block_run):
    r = block_run.result()
    assert r.returncode == 0, f"{block.id} failed:\n{r.stdout[-6000:]}"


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
# Each check parses the numbers a page quotes and compares them with the table they come from, at
# the rounding the page shows: a rerun that moves a result fails here until the page follows.
# Without results/ they skip; where the results are expected (CI runs the pipeline first,
# tests/helpers/ci.py) they fail.

TABLES = ROOT / "results" / "tables"
README, INDEX, RESULTS = ROOT / "README.md", ROOT / "docs" / "index.md", ROOT / "docs" / "results.md"


def table(name: str):
    """A table of results/tables/, or skip (fail where the results are expected)."""
    import pandas as pd
    from helpers.ci import results_expected, skip_or_fail

    path = TABLES / name
    if not path.is_file():
        skip_or_fail(f"needs results/tables/{name} of a pipeline run: snakemake --cores 2", results_expected(),
                     "the results are expected here (CI runs snakemake --cores 2 before pytest)")
    return pd.read_csv(path, comment="#")


def agrees(quoted: str, value: float, scale: float = 1.0) -> bool:
    """``quoted`` (a page's text: '−' minus, '+' sign and thousands separators allowed) is
    ``value * scale`` rounded to the digits it shows."""
    q = quoted.replace("−", "-").replace(",", "").replace("+", "")
    mantissa = q.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exp = int(q.lower().split("e")[1]) if "e" in q.lower() else 0
    return abs(float(q) - value * scale) <= 0.5 * 10.0 ** (exp - decimals) * (1 + 1e-9)


def find(pattern: str, page: Path, n: int | None = None) -> list:
    """Every match of ``pattern`` on ``page`` (at least one, or exactly ``n``): a page that stops
    quoting a number fails here instead of passing unchecked."""
    found = re.findall(pattern, page.read_text(), flags=re.M)
    assert found and (n is None or len(found) == n), \
        f"{page.relative_to(ROOT)} no longer quotes /{pattern}/ as expected ({len(found)} matches)"
    return found


@pytest.mark.needs_results
def test_quoted_wsl_frequencies_are_the_pipelines():
    t = table("wsl_peaks.csv")
    t = t[t["scene"] == "chirp"].set_index(["source", "label"])
    row = r"^\| (WSL\d) \| [\d.]+ kHz \| ([\d.]+) Hz \| ([\d.]+) ± ([\d.]+) Hz \|"
    for page in (README, INDEX, RESULTS):
        found = find(row, page, 3)
        for label, eig, psd, unc in found:
            assert agrees(eig, t.loc[("eigen", label), "freq_hz"]), (page.name, label, eig)
            assert agrees(psd, t.loc[("psd", label), "freq_hz"]), (page.name, label, psd)
            assert agrees(unc, t.loc[("psd", label), "freq_uncertainty_hz"]), (page.name, label, unc)
    # results.md: the relative error of the PSD peak and the localisation, ours / the paper's
    full = r"^\| (WSL\d) \| [\d.]+ kHz \| [\d.]+ Hz \| [\d.]+ ± [\d.]+ Hz \| ([−+\d.]+) % \| \{([\d, ]+)\} / (\{[\d, ]+\}|—) \|"
    for label, rel, ours, theirs in find(full, RESULTS, 3):
        psd = t.loc[("psd", label)]
        assert agrees(rel, psd["rel_error"], 100), (label, rel)
        assert ours.replace(" ", "").replace(",", ";") == psd["peak_particles"], (label, ours)
        paper = psd["paper_peak_particles"]
        assert theirs.strip("{}").replace(" ", "").replace(",", ";") == ("—" if not isinstance(paper, str) else paper)
    # the prose: PSD and eigenmodes agree to X Hz; both are A-B % below the paper
    labels = ["WSL1", "WSL2", "WSL3"]
    gap = max(abs(t.loc[("psd", w), "freq_hz"] - t.loc[("eigen", w), "freq_hz"]) for w in labels)
    below = [-t.loc[(s, w), "rel_error"] for s in ("eigen", "psd") for w in labels]
    for page in (README, RESULTS):
        (hz,) = find(r"agree to ([\d.]+) Hz", page, 1)
        assert agrees(hz, gap), (page.name, hz, gap)
        ((lo, hi),) = find(r"([\d.]+)[-–]([\d.]+) % below the paper", page, 1)
        assert agrees(lo, min(below), 100) and agrees(hi, max(below), 100), (page.name, lo, hi, below)


@pytest.mark.needs_results
def test_quoted_bloch_periods_are_the_pipelines():
    t = table("bloch_oscillations.csv").set_index("scene")
    ms = lambda scene, col: 1e3 * float(t.loc[scene, col])  # noqa: E731
    # the Fig. 5 table on the results page: one row per bloch scene
    row = r"^\| (bo_\w+) \| [^|]+ \| (\d+)–(\d+) / \d+–\d+ \| ([\d.]+) ± ([\d.]+) ms \| ([\d.]+) ms \|"
    rows = find(row, RESULTS)
    assert len(rows) == len(t), f"results.md lists {len(rows)} bloch scenes, the table has {len(t)}"
    for scene, first, last, period, unc, eig in rows:
        assert (int(first), int(last)) == (t.loc[scene, "loc_first_particle"], t.loc[scene, "loc_last_particle"]), scene
        assert agrees(period, ms(scene, "bo_period_s")), (scene, period)
        assert agrees(unc, ms(scene, "bo_period_uncertainty_s")), (scene, unc)
        assert agrees(eig, ms(scene, "bo_period_eigen_s")), (scene, eig)
    # the headline pairs on README and the home page: linear first, then quadratic
    for page in (README, INDEX):
        found = find(r"([\d.]+) ± ([\d.]+) ms", page, 2)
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
def test_figure_copies_are_current():
    from helpers.ci import results_expected, skip_or_fail

    missing = _figures_missing()
    if missing:
        skip_or_fail(f"needs results/figures/ of a full pipeline run ({missing[0]} missing): snakemake --cores 2",
                     results_expected(), "the results are expected here (CI runs snakemake --cores 2 before pytest)")
    r = subprocess.run([sys.executable, str(ROOT / "docs" / "copy_figures.py"), "--check"], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.needs_results
def test_quoted_angle_sensitivity_is_the_pipelines():
    t = table("sensitivities_paper.csv")
    t = t[(t["quantity"] == "WSL1_freq_hz") & (t["parameter"] == "angle_deg")].set_index("contact")
    ((contact, hz),) = find(r"WSL1 depends almost only\s+on contact (\d+) \(the [\d.]+° contact, −(\d+) Hz per degree\)",
                            README, 1)
    assert int(t["derivative"].abs().idxmax()) == int(contact)
    assert agrees(hz, -float(t.loc[int(contact), "derivative"]))


def _robust(t, family: str, resolution: float, role: str):
    r = t[(t["family"] == family) & (t["resolution_deg"] == resolution) & (t["role"] == role)]
    assert len(r) == 1, (family, resolution, role)
    return r.iloc[0]


@pytest.mark.needs_results
def test_quoted_robust_design_shares_are_the_pipelines():
    t = table("robust_design.csv")
    # README and results.md: the whole claim met at 0.3 deg, robust against the rounded fit
    readme = r"in ([\d.]+) % of chains against ([\d.]+) % for the rounded linear fit, and in ([\d.]+) % against ([\d.]+) % for the quadratic"
    ((lin_rob, lin_fit, quad_rob, quad_fit),) = find(readme, README, 1)
    prose = [(r"twice as often \(([\d.]+) % against ([\d.]+) %\)", "linear"),
             (r"the quadratic one in ([\d.]+) % of chains against ([\d.]+) %", "quadratic")]
    quoted = {"linear": [(lin_rob, lin_fit)], "quadratic": [(quad_rob, quad_fit)]}
    for pattern, family in prose:
        quoted[family] += find(pattern, RESULTS, 1)
    for family, pairs in quoted.items():
        rob, fit = (_robust(t, family, 0.3, role).frac_all_claim for role in ("robust", "fit_rounded"))
        for q_rob, q_fit in pairs:
            assert agrees(q_rob, rob, 100) and agrees(q_fit, fit, 100), (family, q_rob, q_fit, rob, fit)
    # results.md, the range alone (quadratic) and the fits at exact angles
    ((rng_rob, rng_fit),) = find(r"\(the range alone: ([\d.]+) % against\s+([\d.]+) %\)", RESULTS, 1)
    assert agrees(rng_rob, _robust(t, "quadratic", 0.3, "robust").frac_range_claim, 100)
    assert agrees(rng_fit, _robust(t, "quadratic", 0.3, "fit_rounded").frac_range_claim, 100)
    ((ex_lin, ex_quad),) = find(r"meet the whole claim in ([\d.]+) % and ([\d.]+) % of chains", RESULTS, 1)
    assert agrees(ex_lin, _robust(t, "linear", 0.3, "fit_exact").frac_all_claim, 100)
    assert agrees(ex_quad, _robust(t, "quadratic", 0.3, "fit_exact").frac_all_claim, 100)
    # the results table: nominal T_B and its std, rounded fit -> robust, the claim shares with
    # their standard errors and the paired gain, the J ratio
    row = (r"^\| (linear|quadratic), ([\d.]+)° \| [^|]+ \| \d+–\d+, ([\d.]+) ms → \d+–\d+, ([\d.]+) ms \| "
           r"([\d.]+) ± ([\d.]+) → ([\d.]+) ± ([\d.]+) ms \((?:gain )?([\d.]+) ± ([\d.]+)\) \| ([^|]+) \| ([\d.]+) ± ([\d.]+) \|")
    rows = find(row, RESULTS, 4)
    for fam, res, t_fit, t_rob, sd_fit, se_fit, sd_rob, se_rob, gain, gain_se, claim, j, j_se in rows:
        fit, rob = (_robust(t, fam, float(res), role) for role in ("fit_rounded", "robust"))
        ms = 1e3
        for q, v in ((t_fit, fit.nominal_bo_period_s), (t_rob, rob.nominal_bo_period_s), (sd_fit, fit.bo_period_std_s),
                     (se_fit, fit.bo_period_std_se_s), (sd_rob, rob.bo_period_std_s), (se_rob, rob.bo_period_std_se_s)):
            assert agrees(q, v, ms), (fam, res, q, v)
        assert agrees(gain, rob.gain_std_ratio) and agrees(gain_se, rob.gain_std_ratio_se), (fam, res, gain)
        assert agrees(j, rob.gain_objective_ratio) and agrees(j_se, rob.gain_objective_ratio_se), (fam, res, j)
        shares = re.fullmatch(r"\s*([\d.]+) ± ([\d.]+) % → ([\d.]+) ± ([\d.]+) %(?: \(\+([\d.]+) ± ([\d.]+) pp\))?\s*", claim)
        none = re.fullmatch(r"\s*0 → 0 of (\d+) chains\s*", claim)
        assert shares or none, (fam, res, claim)
        if none:
            assert fit.frac_all_claim == rob.frac_all_claim == 0 and int(none.group(1)) == rob.n_samples
            continue
        a, a_se, b, b_se, d, d_se = shares.groups()
        for q, v in ((a, fit.frac_all_claim), (a_se, fit.frac_all_claim_se), (b, rob.frac_all_claim),
                     (b_se, rob.frac_all_claim_se)):
            assert agrees(q, v, 100), (fam, res, q, v)
        if d is not None:
            assert agrees(d, rob.gain_claim_fraction, 100) and agrees(d_se, rob.gain_claim_fraction_se, 100)


CALIBRATION_CASES = {"modulus only": "modulus", "stiffening only": "stiffening", "exponent only": "exponent",
                     "modulus + exponent": "modulus_exponent"}
SYMBOLS = {"E": ("youngs_modulus", 1e-9), "s": ("stiffening", 1.0), "n": ("exponent", 1.0)}


@pytest.mark.needs_results
def test_quoted_calibration_is_the_pipelines():
    t = table("calibration.csv")
    exp = t[(t["data"] == "experiment") & t["sigma_model"].str.startswith("angle cov")]
    row = r"^\| (modulus only|stiffening only|exponent only|modulus \+ exponent) \| ([^|]+) \| ([\d.]+) \((\d+)\) \| ([\d.]+) \| (\w+)"
    rows = find(row, RESULTS, 4)
    for name, fitted, chi2, dof, p, verdict in rows:
        case = exp[exp["case"] == CALIBRATION_CASES[name]].set_index("parameter")
        first = case.iloc[0]
        assert agrees(chi2, first.chi2) and int(dof) == first.dof and agrees(p, first.p_value), (name, chi2, dof, p)
        assert first.verdict == verdict, (name, verdict)
        params = re.findall(r"([Esn]) = ([\d.]+) ± ([\d.]+)( GPa)?(?: \(([+−][\d.]+) %\))?", fitted)
        assert len(params) == len(case), (name, fitted)
        for sym, value, std, _, rel in params:
            col, scale = SYMBOLS[sym]
            assert agrees(value, case.loc[col, "fitted"], scale) and agrees(std, case.loc[col, "std"], scale), (name, sym)
            if rel:
                assert agrees(rel, case.loc[col, "rel_change"], 100), (name, rel)
    # the headline: one uniform stiffening by ~X % (s = A +- B)
    ((pct, s, s_std),) = find(r"stiffening of the contacts by ≈ (\d+) % \(s = ([\d.]+) ± ([\d.]+)\)", RESULTS, 1)
    st = exp[exp["case"] == "stiffening"].iloc[0]
    assert agrees(pct, st.rel_change, 100) and agrees(s, st.fitted) and agrees(s_std, st["std"]), (pct, s, s_std)
    # the synthetic proof: three WSLs only, truth -> fitted +- std
    syn = t[t["data"] == "synthetic"]
    for sym, case in (("s", "synthetic_wsl_stiffening"), ("n", "synthetic_wsl_exponent")):
        ((truth, value, std),) = find(rf"\b{sym} = ([\d.]+) → ([\d.]+) ± ([\d.]+)", RESULTS, 1)
        r = syn[syn["case"] == case].iloc[0]
        assert agrees(truth, r.truth) and agrees(value, r.fitted) and agrees(std, r["std"]), (case, value, std)


@pytest.mark.needs_results
def test_quoted_experiment_and_noise_sweep_are_the_pipelines():
    t = table("experiment_vs_simulation.csv").set_index("label")
    row = r"^\| (WSL\d) \| ([\d.]+) \| ([\d.]+) \| ([+\-−][\d.]+e-\d+) \| ([\d;]+) / ([\d;]+) \| (\d+) / (\d+) \| ([\d.]+) % \|"
    for label, sim, exp, rel, p_sim, p_exp, paper_sim, paper_exp, paper_rel in find(row, RESULTS, 3):
        r = t.loc[label]
        assert agrees(sim, r.sim_freq_hz) and agrees(exp, r.exp_freq_hz) and agrees(rel, r.rel_error), (label, sim, exp, rel)
        assert (p_sim, p_exp) == (r.sim_peak_particles, r.exp_peak_particles), label
        assert (float(paper_sim), float(paper_exp)) == (r.paper_sim_freq_hz, r.paper_exp_freq_hz)
        assert agrees(paper_rel, r.paper_rel_error, 100), label
    s = table("noise_sweep_summary.csv").set_index("snr_db")
    ((snr,),) = [find(r"^\| SNR \(dB\) \|((?: [-\d]+ \|)+)$", RESULTS, 1)]
    ((rate,),) = [find(r"^\| success rate \|((?: [\d.]+ \|)+)$", RESULTS, 1)]
    ((found,),) = [find(r"^\| WSLs found \(mean\) \|((?: [\d.]+ \|)+)$", RESULTS, 1)]
    cells = [c.split("|")[:-1] for c in (snr, rate, found)]
    snrs = [float(x) for x in cells[0]]
    assert sorted(snrs, reverse=True) == sorted(s.index, reverse=True), snrs
    for db, a, b in zip(snrs, cells[1], cells[2]):
        assert agrees(a.strip(), s.success_rate[db]) and agrees(b.strip(), s.n_exp_mean[db]), (db, a, b)


@pytest.mark.needs_results
def test_quoted_angle_tolerance_is_the_pipelines():
    t = table("angle_tolerance_summary.csv")
    lin = t[t["method"] == "linear"].set_index("wsl")
    (hw,) = find(r"error uniform in ±([\d.]+)° \(half the experiment", RESULTS, 1)
    lin = lin[lin["half_width_deg"] == float(hw)]
    row = (r"^\| (WSL\d) \(contact \d+, [\d.]+°\) \| ([\d.]+) Hz \| (\d+) \[(\d+), (\d+)\] Hz \| ([\d.]+)–([\d.]+) kHz \| "
           r"([\d.]+) % \| ([\d.]+); ([\d.]+) \| ([\d.]+) \|")
    for label, nom, sd, lo, hi, p05, p95, rel, frac, frac05, mac in find(row, RESULTS, 3):
        r = lin.loc[label]
        for q, v, scale in ((nom, r.freq_nominal_hz, 1), (sd, r.freq_std_hz, 1), (lo, r.freq_std_ci_lo_hz, 1),
                            (hi, r.freq_std_ci_hi_hz, 1), (p05, r.freq_p05_hz, 1e-3), (p95, r.freq_p95_hz, 1e-3),
                            (rel, r.rel_shift_std, 100), (frac, r.pair_energy_fraction_mean, 1),
                            (frac05, r.pair_energy_fraction_p05, 1), (mac, r.mac_min, 1)):
            assert agrees(q, v, scale), (label, q, v)
