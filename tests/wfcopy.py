"""Helpers for end-to-end tests: a private copy of the workflow with a tiny configuration,
and running the Snakemake CLI in it (never in the repository itself)."""
from __future__ import annotations

import copy
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import yaml

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
SNAKEMAKE = [sys.executable, "-m", "snakemake"]

#: A 5-particle chain with two scenes: a 3 ms chirp (one WSL; each job takes ~2 s, mostly
#: Python start-up) and a GMSP centred at its WSL1, at looser tolerances. They are added to the
#: shipped config.yaml, so other sections that name the paper's chain and scenes stay valid.
TINY_CHAIN: dict[str, Any] = {"n_particles": 5, "angles_deg": [90.0, 40.0, 90.0, 40.0]}
TINY_SCENES: dict[str, Any] = {
    "tiny_chirp": {
        "chain": "tiny",
        "excitation": {"kind": "chirp", "f_start_hz": 5000.0, "f_end_hz": 30000.0,
                       "sweep_s": 0.002, "amplitude": {"displacement_m": 3.8e-9}},
        "duration_s": 0.003,
        "solver": {"rtol": 1.0e-6, "atol": 1.0e-6},
        "products": ["eigen", "psd", "wsl_peaks"],
    },
    "tiny_pulse": {
        "chain": "tiny",
        "excitation": {"kind": "gmsp", "f_center_hz": "WSL1", "fwhm_s": 8.2e-4,
                       "amplitude": {"displacement_m": 3.8e-9}},
        "duration_s": 0.0035,  # the pulse lasts until t0 + 2 FWHM = 3.28 ms
        "solver": {"rtol": 1.0e-6, "atol": 1.0e-6},
        "products": ["spacetime"],
    },
}


#: Targets of the tiny chirp scene (never the default target: that runs the paper's scenes).
TINY_TARGETS = ["results/wsl/psd_tiny_chirp.csv", "results/wsl/eigen_tiny_chirp.csv"]
#: (not results/tables/wsl_peaks.csv: it aggregates every wsl_peaks scene, the paper's too)


#: targets that reach every rule of the workflow (tests/workflow/test_every_rule.py)
TARGETS = [
    "results/tables/design_search_linear.csv", "results/tables/design_search_quadratic.csv",
    "results/tables/claims.csv", "results/tables/calibration.csv", "results/tables/model_error.csv",
    "results/tables/stability.csv", "results/tables/noise_sweep.csv", "results/tables/noise_sweep_summary.csv",
    "results/tables/angle_tolerance.csv", "results/tables/amplitude_sweep.csv",
    "results/tables/bloch_oscillations.csv", "results/tables/wsl_peaks.csv",
    "results/figures/fig3.png", "results/figures/fig4.png", "results/figures/fig5.png",
    "results/figures/fig1e.png", "results/figures/fig2.png", "results/tables/contact_law.csv",
    "results/tables/eigenmodes_paper.csv", "results/tables/experiment_vs_simulation.csv",
    "results/benchmarks/work_precision.csv", "results/tables/sensitivities_paper.csv",
    "results/tables/tolerance_budget_pulse_wsl1.csv", "results/tables/robust_design.csv",
]


def shrunk_config() -> dict:
    """config.yaml with its studies shrunk (sweep samples, noise levels, design grids,
    stability and work-precision durations) so that every rule runs in minutes: the
    configuration of the shared pipeline run when the repository's results are not expected."""
    from helpers.fig5_fits import FITTED

    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    wp = cfg["numerics"]["work_precision"]
    wp.update({"duration_s": 5.0e-4, "long_duration_s": 2.0e-3, "repeats": 3,
               "fast_rtols": [1.0e-6, 1.0e-8, 1.0e-10], "stiff_rtols": [1.0e-6, 1.0e-8],
               "scipy_rtols": {"DOP853": [1.0e-7]}, "symplectic_dt_s": {"yoshida4": [5.0e-7]},
               # the 2 ms "long" problem sweeps its chirp 20x faster than the 40 ms one: at the scenes'
               # rtol 1e-8 its error is 2.5e-6, so 1e-6 would (rightly) fail the scenes' tolerance
               "target_error": 1.0e-5})
    cfg["numerics"]["stability"].update({"duration_s": 1.0e-3, "stiff_duration_s": 5.0e-4,
                                         "undamped_duration_s": 5.0e-3, "undamped_sweep_s": 1.0e-3})
    cfg["experiment"]["noise_sweep"].update({"snr_db": [20.0, -20.0], "seeds": 2})
    # (the angle-tolerance Monte Carlo keeps its shipped 2 x 250 chains, ~4 s per batch: the SLURM
    # tests compare their cluster run of it with this run)
    cfg["sweeps"]["amplitude"]["default"] = {"wsl": ["WSL1"], "drives": [0.0043, 0.9]}
    cfg["sensitivity"]["monte_carlo"].update({"sigmas_deg": [0.1, 1.5], "samples": 60})
    cfg["sensitivity"]["budget"]["check_samples"] = 200
    cfg["sensitivity"]["robust_design"].update({"samples": 30, "screen_top_k": 2, "screen_samples": 10, "bootstrap": 10,
                                                "refine": {"span_hz": 100.0, "points": 2}})
    # design grids of a few points around the full searches' winners (tests/helpers/fig5_fits.py),
    # both graded parities; linear's f_b_end axis reaches down to linear_inband's 17.75 kHz
    for name, d in cfg["designs"].items():
        s = d.get("search")
        if not s:
            continue
        won = FITTED[name]
        for key in ("f_b_start_hz", "f_b_mid_hz", "f_b_end_hz"):
            if key in s:
                s[key] = [won[key] - s[key][2], won[key] + s[key][2], s[key][2]]
        if name == "linear":
            s["f_b_end_hz"][0] = FITTED["linear_inband"]["f_b_end_hz"]
        s["graded_contacts"] = ["even", "odd"]
        if "soft_angle_deg" in s:
            s["soft_angle_deg"] = [won["soft_angle_deg"]]
    return cfg


def planned_jobs(dry_run_output: str) -> set[tuple[str, str]]:
    """(rule, wildcards) of each job a ``snakemake -n`` run lists (each job's block runs from its
    ``rule <name>:`` line to the next one; Snakemake separates them by timestamps, not always by
    blank lines)."""
    jobs = set()
    starts = list(re.finditer(r"^(?:local)?rule (\w+):\s*$", dry_run_output, flags=re.M))
    for m, nxt in zip(starts, [*starts[1:], None]):
        if m.group(1) == "all":
            continue
        block = dry_run_output[m.end():nxt.start() if nxt else len(dry_run_output)]
        w = re.search(r"^\s+wildcards: (.*)$", block, flags=re.M)
        jobs.add((m.group(1), w.group(1).strip() if w else ""))
    return jobs


def tiny_config() -> dict[str, Any]:
    """The shipped config.yaml (as read, defaults not filled) plus the tiny chain and scenes."""
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    cfg["chains"]["tiny"] = copy.deepcopy(TINY_CHAIN)
    cfg["scenes"].update(copy.deepcopy(TINY_SCENES))
    return cfg


def workflow_copy(dst: Path, config: dict[str, Any] | str | None = None) -> Path:
    """Copy Snakefile, workflow/ and data_ref/ to ``dst``; write ``config`` (a dict, or YAML
    text taken as is) as its config.yaml (default: the tiny configuration)."""
    dst.mkdir(parents=True, exist_ok=True)
    shutil.copy2(ROOT / "Snakefile", dst / "Snakefile")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for d in ("workflow", "data_ref"):
        shutil.copytree(ROOT / d, dst / d, ignore=ignore, dirs_exist_ok=True)
    if config is None:
        config = tiny_config()
    text = config if isinstance(config, str) else yaml.safe_dump(config, sort_keys=False)
    (dst / "config.yaml").write_text(text)
    return dst


class _Server:
    """The test process's ``tests/snakefork.py --serve``: Snakemake imported once, each run a
    forked child (started on first use, restarted if it died). One run at a time: calls from
    several threads wait for each other."""

    proc: subprocess.Popen[str] | None = None
    lock = threading.Lock()

    @classmethod
    def run(cls, wd: Path, args: Sequence[str], env: dict[str, str], timeout: float) -> tuple[int, bool, str, str]:
        """(exit code, timed out, stdout, stderr) of one run."""
        with cls.lock:
            if cls.proc is None or cls.proc.poll() is not None:
                cls.proc = subprocess.Popen([sys.executable, str(ROOT / "tests" / "snakefork.py"), "--serve"],
                                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                            env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
            assert cls.proc.stdin is not None and cls.proc.stdout is not None
            out, err = wd / ".snakefork.out", wd / ".snakefork.err"
            req = {"wd": str(wd), "args": [*args], "out": str(out), "err": str(err), "env": env, "timeout": timeout}
            cls.proc.stdin.write(json.dumps(req) + "\n")
            cls.proc.stdin.flush()
            line = cls.proc.stdout.readline()
            assert line, f"tests/snakefork.py --serve died (exit {cls.proc.poll()})"
            reply = json.loads(line)
            texts = [f.read_text(errors="replace") for f in (out, err)]
            out.unlink()
            err.unlink()
        return reply["code"], reply["timed_out"], texts[0], texts[1]


def snakemake(wd: Path, *args: str, timeout: float = 300, env: dict[str, str] | None = None,
              **kw: Any) -> subprocess.CompletedProcess[str]:
    """Run the Snakemake CLI in ``wd`` (the venv's snakemake, same interpreter as pytest), with
    ``env`` (default this process's environment) and PYTHONDONTWRITEBYTECODE=1: as a forked child
    of this process's :class:`_Server` (tests/snakefork.py), which has imported Snakemake, its
    plugins and the Snakefile's first import, so a run skips their ~1.6 s of CPU; its own process
    where the package imported could differ (another PYTHONPATH) or other ``subprocess.run``
    arguments are given. Raises ``subprocess.TimeoutExpired`` past ``timeout`` s (the run and its
    jobs killed)."""
    env = {**(os.environ if env is None else env), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [*SNAKEMAKE, *args]
    if kw or env.get("PYTHONPATH") != os.environ.get("PYTHONPATH"):
        return subprocess.run(cmd, cwd=wd, capture_output=True, text=True, timeout=timeout, env=env, check=False, **kw)
    code, timed_out, stdout, stderr = _Server.run(Path(wd).resolve(), args, env, timeout)
    if timed_out:
        raise subprocess.TimeoutExpired(cmd, timeout, stdout, stderr)
    return subprocess.CompletedProcess(cmd, code, stdout, stderr)


def snakemake_many(runs: Sequence[tuple[Path, Sequence[str]]], width: int = 2, timeout: float = 600,
                   pythonpath: Path | None = None) -> list[subprocess.CompletedProcess[str]]:
    """Run the Snakemake CLI once per (working directory, arguments), ``width`` at a time, from one
    interpreter that has imported Snakemake (tests/snakefork.py: each run a forked child calling
    ``snakemake.cli.main``); the same exit codes and output as :func:`snakemake` run by run, without
    paying the ~1.4 s import per run. ``pythonpath``: the package to import (a private copy).
    Runs side by side in one working directory must not write to it (dry runs)."""
    logs = [wd / f".snakefork-{i}.log" for i, (wd, _) in enumerate(runs)]
    payload = [{"wd": str(wd), "args": [*args], "out": str(log)} for (wd, args), log in zip(runs, logs)]
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1", **({"PYTHONPATH": str(pythonpath)} if pythonpath else {})}
    proc = subprocess.run([sys.executable, str(ROOT / "tests" / "snakefork.py"), str(width)], input=json.dumps(payload),
                          capture_output=True, text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, f"tests/snakefork.py failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}"
    codes = json.loads(proc.stdout)
    out = []
    for (wd, args), log, code in zip(runs, logs, codes):
        out.append(subprocess.CompletedProcess([*SNAKEMAKE, *args], code, log.read_text(errors="replace"), ""))
        log.unlink()
    return out


def result_files(wd: Path) -> list[str]:
    """Every file under ``wd/results`` (relative paths, sorted)."""
    base = wd / "results"
    return sorted(str(p.relative_to(wd)) for p in base.rglob("*") if p.is_file()) if base.exists() else []


class Background:
    """A command (default: the Snakemake CLI with ``args``) run in ``wd`` that starts before the
    tests that read it and runs while other tests run (``start``, idempotent), then is waited
    for (``result``). Output goes to ``wd/.test-run.log`` (a pipe could fill and stall the
    run). The run is a process group of its own: a time-out or the end of the session
    interrupts it (SIGINT: Snakemake cancels its cluster jobs and removes incomplete outputs),
    then kills what is left."""

    def __init__(self, wd: Path, args: Sequence[str], timeout: float, command: Sequence[str] = SNAKEMAKE,
                 env: dict[str, str] | None = None, label: str | None = None):
        self.wd, self.args, self.timeout = wd, [*command, *args], float(timeout)
        self.label = label or wd.name
        self.env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"} if env is None else env
        self.proc: subprocess.Popen[bytes] | None = None
        self.t0 = self.started_at = self.ended_at = 0.0
        self.log = wd / ".test-run.log"

    def start(self) -> "Background":
        if self.proc is None:
            with open(self.log, "wb") as out:
                self.proc = subprocess.Popen(self.args, cwd=self.wd, env=self.env, stdout=out,
                                             stderr=subprocess.STDOUT, start_new_session=True)
            self.t0, self.started_at = time.monotonic(), time.time()
        return self

    def result(self) -> subprocess.CompletedProcess[str]:
        """Wait for the run (starting it if nobody did); its output is the ``stdout``."""
        self.start()
        assert self.proc is not None
        try:
            self.proc.wait(timeout=max(1.0, self.timeout - (time.monotonic() - self.t0)))
        except subprocess.TimeoutExpired:
            self.stop()
            raise AssertionError(f"{' '.join(self.args)} in {self.wd} ran past {self.timeout:.0f} s; "
                                 f"its output: {self.log}\n{self.log.read_text(errors='replace')[-3000:]}") from None
        self.ended_at = self.ended_at or self.log.stat().st_mtime
        return subprocess.CompletedProcess(self.proc.args, self.proc.returncode, self.log.read_text(errors="replace"), "")

    @property
    def wall_s(self) -> float:
        """Start to the run's last output (its end, once waited for), s; 0 before."""
        return self.ended_at - self.started_at if self.ended_at else 0.0

    def stop(self) -> None:
        """Interrupt a run still going (SIGINT to its group, 120 s grace, then SIGKILL)."""
        if self.proc is None or self.proc.poll() is not None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGINT)
            self.proc.wait(timeout=120)
        except (subprocess.TimeoutExpired, ProcessLookupError):
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()


#: starters of runs to begin when collection ends, by the fixture name that needs them: tests
#: register them at import (``start_early``), tests/conftest.py calls those whose fixture a
#: selected test uses (pytest_collection_finish), with those tests, so only what will be read runs
EARLY: dict[str, Callable[[list[Any]], object]] = {}
#: every Background started, stopped at the end of the session if still running
STARTED: list[Background] = []
#: scratch directories of the early runs, removed at the end of a session in which every test passed
TEMP_DIRS: list[Path] = []


def scratch(prefix: str) -> Path:
    """A new scratch directory for an early run (pytest's tmp_path does not exist yet)."""
    import tempfile

    d = Path(tempfile.mkdtemp(prefix=prefix))
    TEMP_DIRS.append(d)
    return d


def start_early(fixture: str, starter: Callable[[], object] | Callable[[list[Any]], object],
                with_items: bool = False) -> None:
    """Run ``starter`` when collection ends if a selected test uses ``fixture`` (``with_items``:
    it is given those tests, e.g. to start only their parameters' runs)."""
    EARLY[fixture] = starter if with_items else (lambda _items: starter())  # type: ignore[misc,call-arg]


_WARM_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from helpers.paper import paper_problem
from granular_wsl.integrate.warm import warm_up
chain, exc, model = paper_problem(2e-3)
warm_up(tuple(sys.argv[2:]), chain, exc, model, 1e-4, lanes=int(sys.argv[1]))
"""
#: lane counts of the lock-step kernel the tests run (tests/unit/integrate: 4; the default: 16)
WARM_BATCH_LANES = (16, 4)
#: wall time of :func:`warm_kernels` in this session, s (reported at the end of the session)
WARM_WALL_S: list[float] = []


def warm_kernels(timeout: float = 600) -> None:
    """Compile the kernels the runs and tests share into numba's cache (a load if they are there),
    a process per group of ``integrate.warm.KERNEL_GROUPS`` side by side (the batch group once
    per lane count of :data:`WARM_BATCH_LANES`), before the early runs start: else every run's
    compile_kernels job, started side by side, compiles the same kernels, each paying the full
    compilation (~15 s of CPU per kernel and run). The kernels are the generic ones
    (``GRANULAR_WSL_SPECIALISE_N=none``, tests/conftest.py), the ones the runs and most tests use."""
    from granular_wsl.integrate.warm import KERNEL_GROUPS

    t0 = time.monotonic()
    jobs = [(16, KERNEL_GROUPS["explicit"]), *((lanes, KERNEL_GROUPS["batch"]) for lanes in WARM_BATCH_LANES),
            (16, KERNEL_GROUPS["implicit"])]
    script = _WARM_SCRIPT.format(tests=str(ROOT / "tests"))
    procs = [subprocess.Popen([sys.executable, "-c", script, str(lanes), *group], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True) for lanes, group in jobs]
    failed = []
    for (lanes, group), proc in zip(jobs, procs):
        out, _ = proc.communicate(timeout=timeout)
        if proc.returncode != 0:
            failed.append(f"{group} (lanes {lanes}): exit {proc.returncode}\n{out[-3000:]}")
    if failed:
        raise RuntimeError("compiling the kernels before the early runs failed:\n" + "\n".join(failed))
    WARM_WALL_S.append(time.monotonic() - t0)


def background(wd: Path, args: Sequence[str], timeout: float, **kw: Any) -> Background:
    run = Background(wd, args, timeout, **kw)
    STARTED.append(run)
    return run
