"""Shared fixtures: the paper's chain built from config.yaml, reference tables from data_ref/."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

# The tests run chains of many lengths, most once: the generic DOP853 kernel (one compilation per
# lane count), also in the pipelines they run (their Snakefile keeps a value already set). The
# kernels specialised per length are tested against it in tests/unit/integrate/test_kernel.py.
os.environ.setdefault("GRANULAR_WSL_SPECIALISE_N", "none")

import jsonschema
import pytest
import yaml

from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.config import load_schema, validate_config
from granular_wsl.pipeline.io import read_csv

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


# --- runs shared by the workflow tests (tests/shared_runs.py), started when collection ends -----

@pytest.fixture(scope="session")
def pipeline_run():
    """results/ of a pipeline run of every rule and its configuration (tests/shared_runs.py)."""
    from shared_runs import wait_for_pipeline_run

    return wait_for_pipeline_run()


#: the early runs the selected tests need, by fixture, with those tests; started once
_SELECTED: dict[str, list[pytest.Item]] = {}
#: the xdist group of the tests that read an early run: one worker runs them all and starts the runs
EARLY_GROUP = "early-runs"


def _xdist_worker() -> bool:
    return "PYTEST_XDIST_WORKER" in os.environ


def _early_fixtures(item: pytest.Item) -> set[str]:
    from wfcopy import EARLY

    return set(EARLY) & set(getattr(item, "fixturenames", ()))


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """``-n auto``: a worker per usable core, at least two: the worker given the tests that read the
    early runs mostly waits for them, and on one core a lone worker would wait with nothing beside."""
    return max(2, len(os.sched_getaffinity(0)))


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under pytest-xdist (``-n``), the tests that read an early run form one ``xdist_group``
    (``--dist loadgroup``): the runs exist in the process that started them, so one worker runs
    those tests, starting the runs before its first one, while the other workers run the rest."""
    if not _xdist_worker():
        return
    import shared_runs  # noqa: F401 (registers pipeline_run)

    for item in items:
        if _early_fixtures(item):
            item.add_marker(pytest.mark.xdist_group(EARLY_GROUP))


def pytest_collection_finish(session: pytest.Session) -> None:
    """Start the runs the selected tests will read (``wfcopy.EARLY``), so that they run while the
    tests before them run; first compile the kernels they share (``wfcopy.warm_kernels``). Under
    pytest-xdist the worker given the tests that read them starts them (pytest_runtest_setup)."""
    if session.config.option.collectonly:
        return
    import shared_runs  # noqa: F401 (registers pipeline_run)
    from wfcopy import EARLY

    selected = {fixture: [item for item in session.items if fixture in getattr(item, "fixturenames", ())]
                for fixture in EARLY}
    _SELECTED.update({fixture: items for fixture, items in selected.items() if items})
    if not _xdist_worker():
        _start_early_runs()


def _start_early_runs() -> None:
    from wfcopy import EARLY, warm_kernels

    if _SELECTED:  # once, before the runs that would each compile the same kernels side by side
        warm_kernels()
    for fixture, items in _SELECTED.items():
        EARLY[fixture](items)
    _SELECTED.clear()


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    if _SELECTED and _early_fixtures(item):  # an xdist worker's first test that reads an early run
        _start_early_runs()


def _early_run_lines() -> list[str]:
    import sys

    wf = sys.modules.get("wfcopy")
    lines = [f"kernels compiled before the early runs: {wall:6.1f} s" for wall in getattr(wf, "WARM_WALL_S", [])]
    return lines + [f"early run {run.label}: {run.wall_s:6.1f} s, exit {run.proc.returncode}"
                    for run in getattr(wf, "STARTED", []) if run.wall_s]


_WORKER_LINES: list[str] = []


@pytest.hookimpl(optionalhook=True)
def pytest_testnodedown(node, error) -> None:
    """pytest-xdist: collect a worker's early-run lines for the summary."""
    _WORKER_LINES.extend(getattr(node, "workeroutput", {}).get("early_runs", []))


def pytest_terminal_summary(terminalreporter) -> None:
    """The wall time of each run started early: what the session spent beside the tests."""
    for line in _WORKER_LINES + _early_run_lines():
        terminalreporter.write_line(line)


def pytest_sessionfinish(session: pytest.Session) -> None:
    """Interrupt runs still going; remove the shared run's copy when every test passed."""
    import sys

    wf = sys.modules.get("wfcopy")
    if wf is None:
        return
    for run in wf.STARTED:
        run.stop()
    if hasattr(session.config, "workeroutput"):  # an xdist worker: its lines go to the controller
        session.config.workeroutput["early_runs"] = _early_run_lines()
    if session.testsfailed == 0:
        for d in wf.TEMP_DIRS:
            shutil.rmtree(d, ignore_errors=True)


def shipped_config() -> dict:
    """config.yaml as the pipeline reads it: checked against the schema, defaults filled.

    The semantic checks (``pipeline.checks``) run too, but only a schema error stops here: those
    checks use the library (WSL labels from the eigenmodes, PSD windows), so a fault in the
    library would otherwise turn every test that needs the config's numbers into a setup ERROR.
    The tests of the checks and of the library report such a fault as a failure instead
    (``tests/unit/pipeline/test_config_trust.py::test_shipped_config_labels_resolve`` validates
    the whole file)."""
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    try:
        validate_config(cfg, SCHEMA)  # fills the defaults in place before the semantic checks
    except Exception:
        errors = list(jsonschema.Draft202012Validator(load_schema(SCHEMA)).iter_errors(cfg))
        if errors:
            raise
    return dict(cfg)


@pytest.fixture(scope="session")
def config() -> dict:
    return shipped_config()


@pytest.fixture(scope="session")
def material(config) -> Material:
    return Material.from_config(config["material"])


@pytest.fixture(scope="session")
def paper_chain(config, material):
    return build_chain("paper", config["chains"]["paper"]["angles_deg"], material,
                       config["precompression_N"], Boundary.from_config(config["boundary"]))


@pytest.fixture(scope="session")
def paper_wsl():
    return read_csv(ROOT / "data_ref" / "wsl_frequencies.csv")
