"""Real runs on a SLURM cluster through `--profile profiles/slurm` (marked `slurm`, `slow`).

Needs a running cluster: `tests/cluster/local_slurm.sh start` (root; .ci/run does it) starts a
one-node one on this machine. Without sbatch, a cluster or the executor plugin every test here
skips with the reason; in CI as root (tests/helpers/ci.py) it fails with it instead.

Snakemake runs of one pipeline slice (contact law table, the paper chain's eigenmodes, the
chirp scene's WSL tables, the angle-tolerance Monte Carlo in its batches), each in its own copy
of the workflow with the configuration of the session's shared pipeline run
(tests/shared_runs.py: the repository's own results in CI, a shrunk run elsewhere), which
is the reference. They start when collection ends and run while the other tests run:
  * `faults`: through the profile, while a watcher cancels the contact_law job with `scancel`
    once it runs and SIGKILLs the simulate job's script process on the node; the profile's
    `retries` must resubmit both and the tables must equal the reference's byte for byte;
  * `one_batch`: `--cores 2`, the Monte Carlo tables alone, the same chains in one batch;
  * `fail`: contact_law only, in a copy whose script writes part of its table and then exits 1
    on every attempt; the run must stop naming the rule, the SLURM job id and its log, with no
    table left behind.
The cluster runs are given the test overrides of tests/cluster/profile (status checks 1 s after
submission instead of the plugin's 40 s, squeue instead of sacct: there is no accounting daemon).
"""
from __future__ import annotations

import functools
import importlib.util
import os
import re
import shutil
import signal
import subprocess
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from shared_runs import pipeline_plan
from helpers.ci import cluster_expected, skip_or_fail
from wfcopy import ROOT, background, planned_jobs, scratch, snakemake, start_early, workflow_copy

PROFILE = ROOT / "profiles" / "slurm"
TEST_PROFILE = ROOT / "tests" / "cluster" / "profile"
CLUSTER_SCRIPT = ROOT / "tests" / "cluster" / "local_slurm.sh"

MC_TABLES = ["results/tables/angle_tolerance.csv", "results/tables/angle_tolerance_summary.csv"]
TABLES = [
    "results/tables/contact_law.csv",
    "results/tables/eigenmodes_paper.csv",
    "results/wsl/psd_chirp.csv",
    "results/wsl/eigen_chirp.csv",
    *MC_TABLES,
]
TARGETS = [t for t in TABLES if not t.endswith("_summary.csv")]
RUN_TIMEOUT_S = 1200
#: the profile's groups: a group job holds up to this many sweep points (profiles/slurm group-components)
GROUPED_RULES = {"sweep_angle_tolerance", "sweep_amplitude"}

FAILING_SCRIPT = '''"""Fault injection (tests/workflow/test_slurm_cluster.py): part of the table, then exit 1."""
from pathlib import Path

Path(snakemake.output.table).write_text("alpha_deg,beta\\n1.0,")
raise SystemExit("injected failure: contact_law fails on every attempt")
'''


def _cluster_problem() -> str | None:
    """Why the cluster tests cannot run here, or None."""
    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        return "snakemake-executor-plugin-slurm not installed (pip install -e '.[test]')"
    if shutil.which("sbatch") is None or shutil.which("squeue") is None:
        return ("no SLURM client (sbatch/squeue) on PATH; as root, start a local cluster with "
                f"{CLUSTER_SCRIPT.relative_to(ROOT)} start")
    st = subprocess.run(["bash", str(CLUSTER_SCRIPT), "status"], capture_output=True, text=True, timeout=60)
    if st.returncode != 0:
        return (f"no SLURM cluster answering ({(st.stderr or st.stdout).strip()}); as root, start one with "
                f"{CLUSTER_SCRIPT.relative_to(ROOT)} start")
    return None


_PROBLEM = _cluster_problem()
pytestmark = [pytest.mark.slurm, pytest.mark.slow]


def _monte_carlo(cfg: dict) -> tuple[dict, list[float], int]:
    """(settings, half-widths, batches per half-width) of the config's angle-tolerance study."""
    mc = cfg["sweeps"]["angle_tolerance"]["default"]
    return mc, [float(h) for h in mc["half_widths_deg"]], -(-int(mc["n_samples"]) // int(mc["batch_size"]))


# ---------------------------------------------------------------- cluster helpers

def _squeue(wd: Path) -> list[dict[str, str]]:
    """Jobs (any state slurmctld still remembers) whose working directory is ``wd``."""
    out = subprocess.run(["squeue", "-h", "-t", "all", "-o", "%i|%T|%k|%Z"], capture_output=True,
                         text=True, timeout=30).stdout
    jobs = []
    for line in out.splitlines():
        jid, state, comment, workdir = line.split("|", 3)
        if Path(workdir) == wd:
            jobs.append({"id": jid, "state": state, "comment": comment})
    return jobs


def _job_processes(job_id: str) -> list[tuple[int, str]]:
    """(pid, command line) of the processes on this node that run inside SLURM job ``job_id``."""
    procs = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            env = (d / "environ").read_bytes().split(b"\0")
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if f"SLURM_JOB_ID={job_id}".encode() in env:
            procs.append((int(d.name), cmd))
    return procs


class FaultInjector(threading.Thread):
    """Watches the jobs of one run: `scancel`s the first contact_law job once it has run 1 s,
    SIGKILLs the script process (`...simulate.py`) of the first simulate job. Records what it did."""

    def __init__(self, wd: Path):
        super().__init__(daemon=True)
        self.wd, self.done = wd, threading.Event()
        self.cancelled: str | None = None
        self.killed: tuple[str, int] | None = None
        self.running_since: dict[str, float] = {}

    def run(self) -> None:
        while not self.done.is_set() and not (self.cancelled and self.killed):
            for job in _squeue(self.wd):
                if job["state"] != "RUNNING":
                    continue
                t0 = self.running_since.setdefault(job["id"], time.monotonic())
                if job["comment"] == "rule_contact_law" and self.cancelled is None \
                        and time.monotonic() - t0 > 1.0:
                    subprocess.run(["scancel", job["id"]], check=True, timeout=30)
                    self.cancelled = job["id"]
                elif job["comment"].startswith("rule_simulate") and self.killed is None:
                    for pid, cmd in _job_processes(job["id"]):
                        if cmd.rstrip().endswith("simulate.py"):
                            os.kill(pid, signal.SIGKILL)
                            self.killed = (job["id"], pid)
                            break
            time.sleep(0.2)


# ---------------------------------------------------------------- the three runs

def _cluster_args() -> list[str]:
    return ["--profile", str(PROFILE), "--workflow-profile", str(TEST_PROFILE)]


@functools.lru_cache(maxsize=1)
def _start_runs() -> dict:
    """Copies of the workflow with the shared run's configuration, their runs started (once)."""
    ref = pipeline_plan()
    mc, _, _ = _monte_carlo(ref.config)
    base = scratch("granular-wsl-slurm-")
    one_batch = base / "one_batch.yaml"
    one_batch.write_text(yaml.safe_dump({"sweeps": {"angle_tolerance": {"default": {**mc, "batch_size": mc["n_samples"]}}}},
                                        sort_keys=False))
    wds = {name: workflow_copy(base / name, ref.config_text) for name in ("one_batch", "faults", "fail", "plan")}
    (wds["fail"] / "workflow" / "scripts" / "contact_law.py").write_text(FAILING_SCRIPT)
    jobs = {
        "faults": background(wds["faults"], [*TARGETS, *_cluster_args()], RUN_TIMEOUT_S, label="slurm faults").start(),
        "fail": background(wds["fail"], ["results/tables/contact_law.csv", *_cluster_args()], RUN_TIMEOUT_S,
                           label="slurm fail").start(),
        "one_batch": background(wds["one_batch"], [*MC_TABLES, "--cores", "2", "--configfile", str(one_batch)],
                                RUN_TIMEOUT_S, label="slurm one_batch (local)").start(),
    }
    injector = FaultInjector(wds["faults"])
    injector.start()
    return {"base": base, "wds": wds, "jobs": jobs, "injector": injector}


if _PROBLEM is None:
    start_early("runs", _start_runs)


@pytest.fixture(scope="module")
def runs(pipeline_run):
    if _PROBLEM is not None:
        skip_or_fail(_PROBLEM, cluster_expected(),
                     "CI as root must run the cluster tests (.ci/run starts tests/cluster/local_slurm.sh)")
    started = _start_runs()
    out = {}
    try:
        for name, job in started["jobs"].items():
            res = job.result()
            out[name] = {"wd": job.wd, "rc": res.returncode, "out": res.stdout, "wall_s": job.wall_s}
    finally:
        started["injector"].done.set()
        for job in started["jobs"].values():
            job.stop()
    # the slice's jobs as planned (a dry run in a fresh copy): one SLURM job each, but the
    # profile's groups; read here so that a merge or split of rules is followed, not assumed
    plan = snakemake(started["wds"]["plan"], "-n", *TARGETS, "--cores", "2", timeout=300)
    assert plan.returncode == 0, plan.stderr[-3000:]
    return out | {"injector": started["injector"], "reference": pipeline_run,
                  "planned": planned_jobs(plan.stdout + plan.stderr)}


SUBMIT = re.compile(r"has been submitted with SLURM jobid (\d+) \(log: (\S+)\)\.")


def _submissions(out: str) -> list[tuple[str, str, Path]]:
    """(name, SLURM job id, SLURM log) of every sbatch call the run reports: name is the rule,
    or `group_<group>` for a group job (read from the plugin's log directory layout)."""
    subs = []
    for jid, log in SUBMIT.findall(out):
        m = re.search(r"/slurm_logs/(rule_(\w+?)|group_(\w+?)_\w+)/", log)
        name = m.group(2) if m and m.group(2) else f"group_{m.group(3)}" if m else "?"
        subs.append((name, jid, Path(log)))
    return subs


def _assert_ok(run: dict) -> None:
    assert run["rc"] == 0, run["out"][-4000:]


# ---------------------------------------------------------------- tests

def test_reference_run_has_the_slice(runs):
    ref = runs["reference"].wd
    for t in TABLES:
        assert (ref / t).is_file(), t


def test_cluster_tables_equal_the_reference_byte_for_byte(runs):
    """Through SLURM, with a cancelled and a killed job on the way, the slice gives the same CSVs
    as the shared pipeline run (another DAG, run locally), sweep parts included."""
    _assert_ok(runs["faults"])
    ref, cluster = runs["reference"].wd, runs["faults"]["wd"]
    _, hws, n_batches = _monte_carlo(runs["reference"].config)
    parts = sorted(p.relative_to(cluster) for p in (cluster / "results" / "sweeps" / "angle_tolerance").glob("*.csv"))
    assert len(parts) == len(hws) * n_batches
    for t in [*TABLES, *map(str, parts)]:
        a, b = (ref / t).read_bytes(), (cluster / t).read_bytes()
        assert a == b, f"{t}: cluster table differs from the reference run's"


def test_monte_carlo_through_slurm_equals_one_local_batch(runs):
    """The Monte Carlo in grouped SLURM batches gives the merged tables of the same study run
    locally as one batch: a chain's draws and its nonlinear run do not depend on its batch."""
    _assert_ok(runs["faults"])
    _assert_ok(runs["one_batch"])
    cluster, one = runs["faults"]["wd"], runs["one_batch"]["wd"]
    mc, hws, n_batches = _monte_carlo(runs["reference"].config)
    assert n_batches >= 2, "the configuration's Monte Carlo has one batch: nothing to compare"
    assert len(list((one / "results" / "sweeps" / "angle_tolerance").glob("*.csv"))) == len(hws)
    for t in MC_TABLES:  # the data, byte for byte; the '#' provenance lines name each run's batch size
        data = [[ln for ln in (wd / t).read_text().splitlines() if not ln.startswith("#")] for wd in (cluster, one)]
        assert data[0] == data[1], f"{t}: {n_batches} batches differ from 1"
    table = pd.read_csv(cluster / MC_TABLES[0], comment="#")
    nl = table[table.method == "nonlinear"]
    n, every = int(mc["n_samples"]), int(mc["nonlinear_every"])
    assert sorted(set(nl["sample"])) == list(range(0, n, every)) and len(table) == len(hws) * n * 3 + len(nl)
    assert set(nl.integrator) == {f"simulate_batch({runs['reference'].config['sweeps']['angle_tolerance']['solver']['method']}, lanes=1)"}


def test_cancelled_job_is_retried(runs):
    inj, run = runs["injector"], runs["faults"]
    assert inj.cancelled is not None, "the watcher never saw contact_law running"
    subs = [s for s in _submissions(run["out"]) if s[0] == "contact_law"]
    assert [s[1] for s in subs][0] == inj.cancelled and len(subs) == 2, subs
    assert f"SLURM-job '{inj.cancelled}' failed, SLURM status is: 'CANCELLED'" in run["out"]
    _assert_ok(run)


def test_killed_process_is_retried(runs):
    inj, run = runs["injector"], runs["faults"]
    assert inj.killed is not None, "the watcher never saw simulate's script process"
    subs = [s for s in _submissions(run["out"]) if s[0] == "simulate"]
    assert subs[0][1] == inj.killed[0] and len(subs) == 2, subs
    assert f"SLURM-job '{inj.killed[0]}' failed, SLURM status is: 'FAILED'" in run["out"]
    _assert_ok(run)


def test_sweep_points_share_one_slurm_job(runs):
    """Counts the sbatch calls: one per planned single job, one for all the sweep points (up to
    20 per group job), one per retry; slurmctld's own list of the run's jobs agrees, and the
    group job's SLURM log ran every point."""
    run = runs["faults"]
    _, hws, n_batches = _monte_carlo(runs["reference"].config)
    singles = [j for j in runs["planned"] if j[0] not in GROUPED_RULES]
    points = [j for j in runs["planned"] if j[0] == "sweep_angle_tolerance"]
    assert len(points) == len(hws) * n_batches, points
    subs = _submissions(run["out"])
    groups = [s for s in subs if s[0] == "group_sweeps"]
    assert len(groups) == -(-len(points) // 20), subs
    assert len(subs) == len(singles) + len(groups) + 2, subs  # + the two retries
    assert len(_squeue(run["wd"])) == len(subs)
    group_log = groups[0][2].read_text()
    ran = set(re.findall(r"wildcards: half_width_deg=([\d.]+), batch=(\d+)", group_log))
    assert ran == {(f"{h:g}", str(i)) for h in hws for i in range(n_batches)}, group_log[-3000:]
    assert group_log.count("(Rule: sweep_angle_tolerance)") >= len(points)


def test_group_job_asks_for_one_cpu_and_the_summed_runtime(runs):
    """The group job's members run one after another (the plugin gives the job's Snakemake
    --jobs 1): the profile's per-job CPU cap makes the request 1 CPU, one member's memory and
    the members' summed runtime, not one CPU per member side by side."""
    (_, jid, _), = [s for s in _submissions(runs["faults"]["out"]) if s[0] == "group_sweeps"]
    info = subprocess.run(["scontrol", "show", "job", jid], capture_output=True, text=True, timeout=30).stdout
    with open(PROFILE / "config.yaml") as f:
        member = yaml.safe_load(f)["set-resources"]["sweep_angle_tolerance"]
    at1 = lambda expr: int(eval(str(expr), {"__builtins__": {}}, {"attempt": 1}))  # noqa: E731
    n_points = len([j for j in runs["planned"] if j[0] == "sweep_angle_tolerance"])
    assert re.search(r"\bNumCPUs=1\b", info), info
    assert f"mem={at1(member['mem_mb'])}M" in info, info
    h, m = divmod(n_points * at1(member["runtime"]), 60)
    assert f"TimeLimit={h:02d}:{m:02d}:00" in info, info


def test_job_failing_every_attempt_stops_the_run_with_its_id_and_log(runs):
    run = runs["fail"]
    assert run["rc"] != 0
    subs = _submissions(run["out"])
    assert [s[0] for s in subs] == ["contact_law"] * 3, subs  # retries: 2
    last_id, last_log = subs[-1][1], subs[-1][2]
    out = run["out"]
    assert "Error in rule contact_law:" in out
    assert f"SLURM-job '{last_id}' failed" in out
    assert str(last_log) in out and last_log.is_file()
    assert "injected failure" in last_log.read_text()
    assert not (run["wd"] / "results" / "tables" / "contact_law.csv").exists()
