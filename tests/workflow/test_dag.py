"""What a target plans and what an edit reruns.

(a) From scratch, ``snakemake -n`` of a target on a copy of the shipped workflow plans exactly the
    jobs of that target's own scenes and chains: Fig. 3 the chirp scene's, a user scene on the
    dimer nothing of the paper, a scene's target ``results/scenes/<scene>.done`` that scene's.
(b) After a real run of small scenes on three small chains (a quartz pair and a steel one), each
    edit of a table of (edit, expected jobs) plans exactly the jobs that depend on it: an angle of
    one chain, one scene's drive, its PSD settings, a new product, an overlay switch, and edits of
    the package's code (``pipeline.closure``: a job's code fingerprint covers its script's import
    closure), in a private copy of the package so that the edits touch nothing real.
(c) The fingerprint's import closure, the tables' provenance lines and the per-chain and per-scene
    material, F0 and boundary, at unit level and on the run of (b).
"""
from __future__ import annotations

import ast
import functools
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from wfcopy import (
    ROOT,
    Background,
    background,
    planned_jobs,
    scratch,
    snakemake,
    snakemake_many,
    start_early,
    tiny_config,
    workflow_copy,
)

from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline import closure as cl
from granular_wsl.pipeline.io import gather_csv, read_csv, read_provenance, write_csv
from granular_wsl.pipeline.resolve import chain_settings, resolve_scene
from granular_wsl.pipeline.scene import chain_for_scene

PACKAGE = ROOT / "src" / "granular_wsl"
STEEL = {"density": 7850.0, "youngs_modulus": 2.0e11, "poisson_ratio": 0.3}


def run(wd: Path, *args: str, pythonpath: Path | None = None, timeout: float = 900) -> subprocess.CompletedProcess[str]:
    """The Snakemake CLI in ``wd`` (``wfcopy.snakemake``), importing the package copy ``pythonpath``
    if given (then in an interpreter of its own)."""
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return snakemake(wd, *args, timeout=timeout, env=env)


def dry(wd: Path, targets: list[str], overlay: dict | None = None, pythonpath: Path | None = None) -> set:
    """The jobs ``snakemake -n targets [--configfile config.yaml overlay]`` plans."""
    extra: list[str] = []
    if overlay is not None:
        name = f"overlay_{abs(hash(repr(overlay)))}.yaml"
        (wd / name).write_text(yaml.safe_dump(overlay))
        extra = ["--configfile", "config.yaml", name]  # after the targets: it takes every later word
    res = run(wd, "-n", "--cores", "2", *targets, *extra, pythonpath=pythonpath)
    assert res.returncode == 0, res.stderr[-3000:]
    return planned_jobs(res.stdout + res.stderr)


def jobs(*specs: str) -> set[tuple[str, str]]:
    """'rule' or 'rule:key=value' -> (rule, wildcards) as planned_jobs reports them."""
    return {(s.split(":", 1)[0], s.split(":", 1)[1] if ":" in s else "") for s in specs}


# ------------------------------------------------------------------ (a) plans from scratch
USER_DIMER = {"scenes": {"user": {"chain": "dimer", "duration_s": 0.003, "products": ["wsl_peaks"],
                                  "excitation": {"kind": "chirp", "sweep_s": 0.002,
                                                 "amplitude": {"displacement_m": 3.8e-9}}}}}


def _bo_scene(chain: str) -> dict:
    return {"scenes": {"user_bo": {"chain": chain, "duration_s": 0.01, "products": ["bloch"],
                                   "excitation": {"kind": "gmsp", "f_center_hz": 18000.0, "fwhm_s": 8.2e-4,
                                                  "amplitude": {"displacement_m": 3.8e-9}}}}}


PAPER_ANGLES = yaml.safe_load((ROOT / "config.yaml").read_text())["chains"]["paper"]["angles_deg"]
STEEL_BESIDE = {"chains": {"paper_steel": {"angles_deg": PAPER_ANGLES, "material": STEEL}},
                "scenes": {"steel_chirp": {"chain": "paper_steel", "duration_s": 0.003, "products": ["eigen", "psd"],
                                           "excitation": {"kind": "chirp", "sweep_s": 0.002,
                                                          "amplitude": {"displacement_m": 3.8e-9}}}}}
CHIRP = ["chain:chain=paper", "compile_kernels:group=explicit", "simulate:scene=chirp", "psd:scene=chirp"]
EXPERIMENT = ["ldv_record:scene={s}", "experiment:scene={s}"]

FRESH_CASES = {
    # Fig. 3 reads the chirp scene's own PSD and WSL tables: nothing of the other chirp scenes,
    # no work-precision report
    "fig3": (["results/figures/fig3.png"], None,
             jobs(*CHIRP, *(e.format(s="chirp") for e in EXPERIMENT), "fig3")),
    "fig4": (["results/figures/fig4.png"], None,
             jobs(*CHIRP, *(f"{r}:scene={s}" for s in ("pulse_wsl1", "pulse_wsl2")
                            for r in ("simulate", "spacetime", "ldv_record", "experiment")), "fig4")),
    "one paper scene": (["results/scenes/chirp.done"], None,
                        jobs(*CHIRP, *(e.format(s="chirp") for e in EXPERIMENT), "wsl_eigen:scene=chirp",
                             "scene:scene=chirp")),
    "a user scene on the dimer": (["results/scenes/user.done"], USER_DIMER,
                                  jobs("chain:chain=dimer", "compile_kernels:group=explicit", "simulate:scene=user",
                                       "psd:scene=user", "wsl_eigen:scene=user", "scene:scene=user")),
    "a bloch scene on the dimer": (["results/scenes/user_bo.done"], _bo_scene("dimer"),
                                   jobs("chain:chain=dimer", "compile_kernels:group=explicit",
                                        "simulate:scene=user_bo", "bloch:scene=user_bo", "scene:scene=user_bo")),
    # a design's chain is its search and fit: those of that design only
    "a bloch scene on a fitted design": (["results/scenes/user_bo.done"], _bo_scene("linear"),
                                         jobs("design_search:chain=linear", "design_fit:chain=linear",
                                              "compile_kernels:group=explicit", "simulate:scene=user_bo",
                                              "bloch:scene=user_bo", "scene:scene=user_bo")),
    "a steel chain beside the quartz one": (["results/scenes/steel_chirp.done", "results/tables/eigenmodes_paper.csv"],
                                            STEEL_BESIDE,
                                            jobs("chain:chain=paper", "chain:chain=paper_steel",
                                                 "compile_kernels:group=explicit", "simulate:scene=steel_chirp",
                                                 "psd:scene=steel_chirp", "wsl_eigen:scene=steel_chirp",
                                                 "scene:scene=steel_chirp")),
}


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    return workflow_copy(tmp_path_factory.mktemp("shipped"), (ROOT / "config.yaml").read_text())


@pytest.mark.slow
def test_targets_plan_only_their_own_jobs(shipped):
    planned = {name: dry(shipped, targets, overlay) for name, (targets, overlay, _) in FRESH_CASES.items()}
    wrong = {name: (sorted(planned[name] - want), sorted(want - planned[name]))
             for name, (_, _, want) in FRESH_CASES.items() if planned[name] != want}
    assert not wrong, f"(extra, missing) jobs per target: {wrong}"


@pytest.mark.slow
def test_only_a_lock_step_monte_carlo_compiles_the_batch_kernel(shipped):
    # lanes = 1 (shipped): every run a single-chain run, the explicit group's kernel; lanes = 16: the
    # batch group's kernel too, compiled for 16 lanes, and nothing else of the plan changes
    target = ["results/tables/angle_tolerance.csv"]
    one, sixteen = (dry(shipped, target, overlay) for overlay in
                    (None, {"sweeps": {"angle_tolerance": {"lanes": 16}}}))
    assert {w for r, w in one if r == "compile_kernels"} == {"group=explicit"}
    assert sixteen - one == jobs("compile_kernels:group=batch")


@pytest.mark.slow
def test_the_gathered_tables_gather(shipped):
    # wsl_peaks.csv gathers every wsl_peaks scene and its solver-error column the work-precision
    # report; the default target runs the verification studies
    planned = dry(shipped, ["results/tables/wsl_peaks.csv"])
    assert jobs("work_precision", "simulate:scene=chirp_tau_printed", "simulate:scene=chirp_linearised") <= planned
    planned = dry(shipped, [])
    assert jobs("work_precision", "stability", "wsl_table", "bloch_table", "model_error_table") <= planned
    assert not [j for j in planned if j[0] == "scene"]  # `all` asks for the products, not the markers


# ------------------------------------------------------------------ (b) what an edit reruns
SMALL_CHAINS = {"tiny_b": {"angles_deg": [90.0, 60.0, 90.0, 60.0]},
                "tiny_steel": {"angles_deg": [90.0, 40.0, 90.0, 40.0], "material": STEEL}}
SMALL_SCENES = {
    "tiny_b_chirp": {"chain": "tiny_b", "duration_s": 0.003, "products": ["psd", "wsl_peaks"],
                     "solver": {"rtol": 1.0e-6, "atol": 1.0e-6},
                     "excitation": {"kind": "chirp", "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}}},
    "tiny_steel_eigen": {"chain": "tiny_steel", "duration_s": 0.003, "products": ["eigen"],
                         "excitation": {"kind": "chirp", "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}}},
    "tiny_50N": {"chain": "tiny", "duration_s": 0.003, "products": ["eigen"], "precompression_N": 50.0,
                 "excitation": {"kind": "chirp", "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}}},
    "tiny_as_steel": {"chain": "tiny", "duration_s": 0.003, "products": ["eigen"], "material": STEEL,
                      "excitation": {"kind": "chirp", "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}}},
}
SMALL_TARGETS = [f"results/scenes/{s}.done" for s in ("tiny_chirp", "tiny_pulse", *SMALL_SCENES)]


def small_config() -> dict:
    cfg = tiny_config()
    cfg["chains"].update(SMALL_CHAINS)
    cfg["scenes"].update(SMALL_SCENES)
    return cfg


@functools.lru_cache(maxsize=1)
def _small_run() -> tuple[Background, Path]:
    """The small scenes run, with a private copy of the package (its numba cache included: copied
    after tests/conftest.py compiled the shared kernels), started when collection ends."""
    base = scratch("granular-wsl-dag-small-")
    pkg = base / "pkg"
    shutil.copytree(PACKAGE, pkg / "granular_wsl")
    wd = workflow_copy(base / "wf", small_config())
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", "PYTHONPATH": str(pkg)}
    return background(wd, ["--cores", "2", *SMALL_TARGETS], 1500, env=env, label="test_dag small scenes").start(), pkg


start_early("small", _small_run)


@pytest.fixture(scope="module")
def small():
    job, pkg = _small_run()
    res = job.result()
    assert res.returncode == 0, res.stdout[-4000:]
    return job.wd, pkg


TINY_ANGLES = [90.0, 40.5, 90.0, 40.0]  # the tiny chain with contact 2 moved by 0.5 deg
ON_TINY = jobs("chain:chain=tiny", "simulate:scene=tiny_chirp", "simulate:scene=tiny_pulse", "psd:scene=tiny_chirp",
               "wsl_eigen:scene=tiny_chirp", "spacetime:scene=tiny_pulse", "wsl_eigen:scene=tiny_50N",
               "wsl_eigen:scene=tiny_as_steel",
               *(f"scene:scene={s}" for s in ("tiny_chirp", "tiny_pulse", "tiny_50N", "tiny_as_steel")))
OVERLAY_CASES = {
    "nothing changed": (None, set()),
    "one angle of one chain": ({"chains": {"tiny": {"angles_deg": TINY_ANGLES}}}, ON_TINY),
    "one scene's drive": ({"scenes": {"tiny_pulse": {"excitation": {"amplitude": {"displacement_m": 4.0e-9}}}}},
                          jobs("simulate:scene=tiny_pulse", "spacetime:scene=tiny_pulse", "scene:scene=tiny_pulse")),
    "one scene's PSD settings": ({"scenes": {"tiny_chirp": {"psd": {"f_max_hz": 40000.0}}}},
                                 jobs("psd:scene=tiny_chirp", "scene:scene=tiny_chirp")),
    "a new product of a scene": ({"scenes": {"tiny_b_chirp": {"products": ["psd", "wsl_peaks", "spacetime"]}}},
                                 jobs("spacetime:scene=tiny_b_chirp", "scene:scene=tiny_b_chirp")),
    "the steel chain's modulus": ({"chains": {"tiny_steel": {"material": {"youngs_modulus": 2.1e11}}}},
                                  jobs("chain:chain=tiny_steel", "wsl_eigen:scene=tiny_steel_eigen",
                                       "scene:scene=tiny_steel_eigen")),
    "one scene's material": ({"scenes": {"tiny_as_steel": {"material": {"poisson_ratio": 0.29}}}},
                             jobs("wsl_eigen:scene=tiny_as_steel", "scene:scene=tiny_as_steel")),
}


@pytest.fixture(scope="module")
def config_edit_plans(small) -> dict[str, set]:
    """The jobs ``snakemake -n`` plans for each of OVERLAY_CASES on the small run (dry runs, two
    at a time from one Snakemake import: wfcopy.snakemake_many)."""
    wd, pkg = small
    args = {}
    for case, (overlay, _) in OVERLAY_CASES.items():
        args[case] = ["-n", "--cores", "2", *SMALL_TARGETS]
        if overlay is not None:
            name = f"overlay_{abs(hash(repr(overlay)))}.yaml"
            (wd / name).write_text(yaml.safe_dump(overlay))
            args[case] += ["--configfile", "config.yaml", name]  # after the targets: it takes every later word
    runs = snakemake_many([(wd, a) for a in args.values()], pythonpath=pkg)
    out = {}
    for case, res in zip(args, runs):
        assert res.returncode == 0, f"{case}: {res.stdout[-3000:]}"
        out[case] = planned_jobs(res.stdout)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("case", OVERLAY_CASES)
def test_a_config_edit_reruns_what_depends_on_it(config_edit_plans, case):
    assert config_edit_plans[case] == OVERLAY_CASES[case][1]


def _edit(path: Path, text: str) -> tuple[str, int]:
    """Append ``text`` to ``path``; return its text and mtime, to put back (numba's cache of the
    compiled kernels checks their sources' mtimes)."""
    old = path.read_text(), path.stat().st_mtime_ns
    path.write_text(old[0] + text)
    return old


CODE_CASES = {
    # comments and formatting are not code: a comment in every module reruns nothing
    "a comment in every module": ("*", "\n# a comment\n", set()),
    # the Fig. 5 design study: no small scene's job imports it (simulations did, through the config checks)
    "the design study": ("studies/design.py", "\nEDITED = 1\n", set()),
    "the tolerance study": ("studies/tolerance.py", "\nEDITED = 1\n", set()),
    "the recordings format": ("pipeline/recordings.py", "\nEDITED = 1\n", set()),
    "the space-time analysis": ("analysis/spacetime.py", "\nEDITED = 1\n",
                                jobs("spacetime:scene=tiny_pulse", "scene:scene=tiny_pulse")),
    "the compiled Radau": ("integrate/radau.py", "\nEDITED = 1\n",
                           jobs("compile_kernels:group=explicit", "simulate:scene=tiny_chirp",
                                "simulate:scene=tiny_pulse", "simulate:scene=tiny_b_chirp", "psd:scene=tiny_chirp",
                                "psd:scene=tiny_b_chirp", "spacetime:scene=tiny_pulse",
                                *(f"scene:scene={s}" for s in ("tiny_chirp", "tiny_pulse", "tiny_b_chirp")))),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", CODE_CASES)
def test_a_code_edit_reruns_the_jobs_whose_code_it_is(small, case):
    wd, pkg = small
    where, text, want = CODE_CASES[case]
    files = sorted((pkg / "granular_wsl").rglob("*.py")) if where == "*" else [pkg / "granular_wsl" / where]
    old = {f: _edit(f, text) for f in files}
    try:
        assert dry(wd, SMALL_TARGETS, pythonpath=pkg) == want
    finally:
        for f, (text0, mtime) in old.items():
            f.write_text(text0)
            os.utime(f, ns=(mtime, mtime))


@pytest.mark.slow
def test_an_overlay_switch_reruns_the_scenes_it_changes(small):
    wd, pkg = small
    a = {"scenes": {"tiny_pulse": {"duration_s": 0.004}}}
    b = {"scenes": {"tiny_chirp": {"psd": {"f_max_hz": 40000.0}}}}
    (wd / "a.yaml").write_text(yaml.safe_dump(a))
    res = run(wd, "--cores", "2", *SMALL_TARGETS, "--configfile", "config.yaml", "a.yaml", pythonpath=pkg)
    assert res.returncode == 0, res.stderr[-3000:]
    try:  # from overlay a to overlay b: a's scene goes back, b's changes
        assert dry(wd, SMALL_TARGETS, b, pythonpath=pkg) == jobs(
            "simulate:scene=tiny_pulse", "spacetime:scene=tiny_pulse", "scene:scene=tiny_pulse",
            "psd:scene=tiny_chirp", "scene:scene=tiny_chirp")
    finally:
        res = run(wd, "--cores", "2", *SMALL_TARGETS, pythonpath=pkg)
        assert res.returncode == 0, res.stderr[-3000:]


# ------------------------------------------------------------------ (c) on the run of (b)
def _quartz() -> Material:
    return Material.from_config(yaml.safe_load((ROOT / "config.yaml").read_text())["material"])


def _steel() -> Material:
    return Material.from_config({**yaml.safe_load((ROOT / "config.yaml").read_text())["material"], **STEEL})


BND = Boundary(4.2e7, 1.5e8)


@pytest.mark.slow
def test_a_steel_and_a_quartz_chain_side_by_side(small):
    wd, _ = small
    angles = SMALL_CHAINS["tiny_steel"]["angles_deg"]  # the tiny chain's angles
    for name, mat in (("tiny", _quartz()), ("tiny_steel", _steel())):
        table = read_csv(wd / "results" / "chains" / f"{name}.csv")
        ref = build_chain(name, angles, mat, 100.0, BND)
        # beta to the 12 digits the table keeps
        np.testing.assert_allclose(table["beta"], ref.beta, rtol=1e-11)
        assert table["mass_kg"].iloc[0] == pytest.approx(mat.mass, rel=1e-11)
        modes = read_csv(wd / "results" / "tables" / f"eigenmodes_{name}.csv").drop_duplicates("mode")
        np.testing.assert_allclose(modes["freq_hz"], eigenmodes(ref).freq_hz, rtol=1e-10)
        assert read_provenance(wd / "results" / "chains" / f"{name}.csv")["physics"][f"chain={name}"]["material"][
            "density"] == mat.density


@pytest.mark.slow
def test_a_scenes_eigenmodes_use_its_own_f0_and_material(small):
    # 50 N and steel on the 100 N quartz chain: the scene's eigenmode table is at its own
    # settings, the chain's stays at the chain's
    wd, _ = small
    angles = SMALL_CHAINS["tiny_steel"]["angles_deg"]
    chain_table = read_csv(wd / "results" / "tables" / "eigenmodes_tiny.csv").drop_duplicates("mode")
    for scene, mat, f0 in (("tiny_50N", _quartz(), 50.0), ("tiny_as_steel", _steel(), 100.0)):
        t = read_csv(wd / "results" / "eigenmodes" / f"{scene}.csv").drop_duplicates("mode")
        ref = eigenmodes(build_chain("tiny", angles, mat, f0, BND)).freq_hz
        np.testing.assert_allclose(t["freq_hz"], ref, rtol=1e-10)  # beta to 12 digits in the table
        assert not np.allclose(t["freq_hz"], chain_table["freq_hz"], rtol=1e-3)
        prov = read_provenance(wd / "results" / "eigenmodes" / f"{scene}.csv")["physics"][scene]
        assert prov["precompression_N"] == f0 and prov["material"]["density"] == mat.density
        wsl = read_csv(wd / "results" / "wsl" / f"eigen_{scene}.csv")
        for f in wsl["freq_hz"]:  # its WSLs are among its own modes
            assert np.min(np.abs(ref - f)) < 1e-6 * f


@pytest.mark.slow
def test_every_table_records_what_made_it(small):
    wd, _ = small
    tables = sorted((wd / "results").rglob("*.csv"))
    assert len(tables) >= 15
    for path in tables:
        prov = read_provenance(path)
        rel = path.relative_to(wd).as_posix()
        assert {"package_version", "rule", "config_hash", "code_fingerprint"} <= set(prov), rel
        if not rel.startswith("results/benchmarks/kernels/"):  # the warm-up runs on data_ref/, not the config
            assert prov["physics"], rel
            for settings in prov["physics"].values():
                assert {"material", "precompression_N", "boundary"} <= set(settings), rel
        # the data below the '#' lines is the table
        lines = path.read_text().splitlines()
        body = [ln for ln in lines if not ln.startswith("#")]
        assert all(ln.startswith("#") for ln in lines[:len(lines) - len(body)]), rel
        pd.testing.assert_frame_equal(read_csv(path), pd.read_csv(path, comment="#", low_memory=False))


# ------------------------------------------------------------------ (c) unit level
def _package(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def _closure(pkg: Path, script: str) -> list[str]:
    graph = cl.import_graph(pkg)
    own = cl._parse(script.encode(), "__script__", False, pkg.name)
    return cl.import_closure(own.imports, graph, [own])


def test_the_closure_follows_imports_and_lazy_registries(tmp_path):
    pkg = _package(tmp_path / "pkg", {
        "__init__.py": "",
        "low/__init__.py": "from .a import A\n",
        "low/a.py": "A = 1\n",
        "low/b.py": "B = 2\n",
        "mid/__init__.py": "",
        "mid/user.py": "from ..low.a import A\n",
        # a registry loading its modules by a computed name, in a function: as integrate.methods
        "reg/__init__.py": "import importlib\n\ndef __getattr__(name):\n"
                           "    return getattr(importlib.import_module(f'{__name__}.{LAZY[name]}'), name)\n\n"
                           "LAZY = {'run_x': 'x'}\n",
        "reg/table.py": "import importlib\nNAMES = ('y',)\n\n"
                        "def runner(n):\n    return importlib.import_module(f'pkg.reg.{n}')\n",
        "reg/x.py": "run_x = 1\n",
        "reg/y.py": "Y = 1\n",
        "reg/user.py": "from . import table\n\ndef go():\n    return table.runner('y')\n",
        "top.py": "from .mid.user import A\n",
    })
    assert _closure(pkg, "from pkg.top import A\n") == ["pkg", "pkg.low", "pkg.low.a", "pkg.mid", "pkg.mid.user",
                                                        "pkg.top"]  # not pkg.low.b
    # PEP 562: the package's lazy modules load for a name it does not define, not for its own names
    assert "pkg.reg.x" not in _closure(pkg, "from pkg.reg import LAZY\n")
    assert "pkg.reg.x" in _closure(pkg, "from pkg.reg import run_x\n")
    # a function that imports by a computed name: its registry's modules join the closure of its callers only
    assert "pkg.reg.y" not in _closure(pkg, "from pkg.reg.table import NAMES\n")
    assert "pkg.reg.y" in _closure(pkg, "from pkg.reg.user import go\n")


def test_fingerprints_follow_the_code_not_its_comments(tmp_path):
    pkg = tmp_path / "granular_wsl"
    shutil.copytree(PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    scripts = ROOT / "workflow" / "scripts"
    before = cl.script_fingerprints(scripts, pkg)
    assert set(before) == {p.stem for p in scripts.glob("*.py")} and all(len(v) == 16 for v in before.values())
    assert cl.script_fingerprints(scripts, pkg) == before  # stable, and the second start reads the cache
    for f in pkg.rglob("*.py"):  # comments and a reformatted line are not code
        f.write_text("# a comment\n" + f.read_text().replace("from __future__ import annotations",
                                                             "from __future__ import (annotations)"))
    assert cl.script_fingerprints(scripts, pkg) == before
    tol = pkg / "studies" / "tolerance.py"
    tol.write_text(tol.read_text() + "\nEDITED = 1\n")
    after = cl.script_fingerprints(scripts, pkg)
    assert {s for s in before if before[s] != after[s]} == {"tolerance_budget"}
    io = pkg / "pipeline" / "io.py"  # every script writes through pipeline.io
    io.write_text(io.read_text() + "\nEDITED = 1\n")
    assert all(v != after[s] for s, v in cl.script_fingerprints(scripts, pkg).items())


@pytest.mark.slow
def test_the_closure_covers_what_a_script_loads(tmp_path):
    # an independent route: the package modules a fresh interpreter holds after a script's imports
    graph = cl.import_graph()

    def loaded_modules(script: Path) -> set[str]:
        head = "\n".join(ast.unparse(n) for n in ast.parse(script.read_text()).body
                         if isinstance(n, (ast.Import, ast.ImportFrom)))
        code = head + "\nimport sys\nprint('\\n'.join(m for m in sys.modules if m.startswith('granular_wsl')))"
        return set(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                  cwd=tmp_path).stdout.split())

    scripts = sorted((ROOT / "workflow" / "scripts").glob("*.py"))
    with ThreadPoolExecutor(2) as pool:  # a fresh interpreter per script, two at a time
        loaded = dict(zip(scripts, pool.map(loaded_modules, scripts)))
    for script in scripts:
        own = cl._parse(script.read_bytes(), "__script__", False)
        closure = set(cl.import_closure(own.imports, graph, [own]))
        assert loaded[script] <= closure, f"{script.name}: loads {sorted(loaded[script] - closure)} outside its closure"


def test_every_job_that_integrates_runs_the_kernels_of_the_warm_up():
    # compile_kernels' fingerprint is the front door's closure; each job that takes its tables must
    # run all of it, so that the warm-up never reruns without them (workflow/rules/integrate.smk)
    graph = cl.import_graph()
    kernels = set(cl.import_closure(["granular_wsl.integrate.ivp"], graph))
    users = set()  # the scripts of the rules with a kernels table among their inputs
    for smk in (ROOT / "workflow" / "rules").glob("*.smk"):
        for block in re.split(r"\nrule ", smk.read_text())[1:]:
            if re.search(r"results/benchmarks/kernels/|batch_kernel_tables", block.split("output:")[0]):
                users.add(re.search(r"scripts/(\w+)\.py", block).group(1))
    assert {"simulate", "sweep_amplitude", "sweep_angle_tolerance", "work_precision", "stability"} <= users
    for script in users:
        own = cl._parse((ROOT / "workflow" / "scripts" / f"{script}.py").read_bytes(), "__script__", False)
        missing = kernels - set(cl.import_closure(own.imports, graph, [own]))
        assert not missing, f"{script}: its closure lacks {sorted(missing)}"


def test_table_provenance_adds_lines_above_the_same_bytes(tmp_path):
    table = pd.DataFrame({"scene": ["a", "b"], "freq_hz": [20387.6366942, np.nan], "n": [1, 2],
                          "note": ["x, y", ""]})
    plain, stamped = tmp_path / "plain.csv", tmp_path / "stamped.csv"
    write_csv(plain, table)
    prov = {"package_version": "1", "rule": "r", "wildcards": {"scene": "a"}, "config_hash": "0123",
            "code_fingerprint": "abcd", "physics": {"a": {"material": {"density": 2187.0}, "precompression_N": 50.0,
                                                          "boundary": {}}}}
    write_csv(stamped, table, provenance=prov)
    text = stamped.read_text()
    assert text.endswith(plain.read_text()) and text != plain.read_text()
    assert all(ln.startswith("# ") for ln in text[:-len(plain.read_text())].splitlines())
    assert read_provenance(stamped) == prov and read_provenance(plain) == {}
    pd.testing.assert_frame_equal(read_csv(stamped), read_csv(plain))
    with pytest.raises(ValueError, match="unknown keys"):
        write_csv(stamped, table, provenance={"made_by": "me"})


def test_a_gathered_table_has_the_rows_as_written(tmp_path):
    # per-scene rows written one by one and gathered as text equal the rows written together:
    # mixed columns, NaN, integers, floats, text with commas
    rows = [{"scene": "a", "x": 1.0, "k": 3, "only_a": "p, q"},
            {"scene": "b", "x": np.nan, "k": 4, "only_b": 2.5e-9},
            {"scene": "c", "x": 1.0 / 3.0, "k": 5, "only_a": ""}]
    parts = []
    for r in rows:
        parts.append(tmp_path / f"{r['scene']}.csv")
        write_csv(parts[-1], pd.DataFrame([r]), provenance={"rule": "part"})
    joint, gathered = tmp_path / "joint.csv", tmp_path / "gathered.csv"
    write_csv(joint, pd.DataFrame(rows))
    write_csv(gathered, gather_csv(parts))
    assert gathered.read_bytes() == joint.read_bytes()


def test_chain_and_scene_settings_inherit_and_override():
    cfg = small_config()
    cfg["chains"]["tiny_b"].update({"precompression_N": 60.0, "boundary": {"k_wall_N_per_m": 2.0e8}})
    cfg["scenes"]["tiny_b_chirp"]["boundary"] = {"k_actuator_N_per_m": 5.0e7}
    cfg.setdefault("contact_law", {"eccentricity": "approx"})
    steel = chain_settings(cfg, "tiny_steel")
    assert steel["material"] == {**cfg["material"], **STEEL} and steel["precompression_N"] == cfg["precompression_N"]
    b = resolve_scene(cfg, "tiny_b_chirp")  # the chain's F0 and wall spring, the scene's actuator spring
    assert b["precompression_N"] == 60.0 and b["boundary"] == {"k_actuator_N_per_m": 5.0e7, "k_wall_N_per_m": 2.0e8}
    assert b["material"] == cfg["material"] == b["chain_material"]
    own = resolve_scene(cfg, "tiny_as_steel")  # a scene's own material on a quartz chain
    assert own["material"] == {**cfg["material"], **STEEL} and own["chain_material"] == cfg["material"]
    table = pd.DataFrame({"angle_deg": [90.0, 40.0, 90.0, 40.0]})
    table["beta"] = build_chain("tiny", table["angle_deg"], _quartz(), 100.0, BND).beta
    steel_chain = chain_for_scene(own, table)  # beta from Eq. (2) at the scene's material, not the table's
    ref = build_chain("tiny", table["angle_deg"], _steel(), 100.0, BND)
    np.testing.assert_array_equal(steel_chain.beta, ref.beta)
    assert steel_chain.mass == ref.mass
    quartz_chain = chain_for_scene(resolve_scene(cfg, "tiny_chirp"), table)  # the table's beta
    np.testing.assert_array_equal(quartz_chain.beta, table["beta"])
