"""Where a pipeline run spends its time: the jobs, the critical path, the per-job overhead.

    python benchmarks/pipeline.py report [DIR]       # a finished run in DIR (default: .)
    python benchmarks/pipeline.py imports [--runs 3] # start-up cost of every workflow script
    python benchmarks/pipeline.py loop [--chain dimer] [--keep]
                                                     # in a fresh copy of the working tree:
                                                     # clean run, no-op rerun, one-angle change

report. Every rule writes ``benchmark:`` files under ``results/benchmarks/rules/`` (wall ``s``,
``cpu_time``, ``max_rss``; Snakemake's own measurement of the job process). The job graph comes
from ``snakemake --detailed-summary`` (each output with its rule, log and input files): a job is
one (rule, log), its benchmark file is ``rules/<rule>.tsv`` or ``rules/<rule>/<log name>.tsv``.
The file's modification time is the job's end. Printed: the jobs by rule, the sum of job wall
times against the run's wall time on the given cores (what the scheduler and Snakemake itself
add), and the critical path (the chain of dependent jobs with the largest summed wall time: no
number of cores makes the run shorter than it).

imports. A Snakemake ``script:`` job is a fresh interpreter that imports ``snakemake.script``,
then the script's own imports, before any work: the per-job overhead. Each script's top-level
import statements are run in a fresh interpreter ``--runs`` times; the minimum is printed, with
the bare interpreter and ``import snakemake.script`` for scale.

loop. The everyday loop, in a temporary copy of the working tree (tracked files) sharing this
environment: ``snakemake --cores N`` from clean, the same again (nothing to do), then one contact
angle of one chain changed by a config overlay: the jobs Snakemake plans (``-n``) and the time to
run them. The numba cache is this environment's (warm after the first run on a machine). Printed
beside: Snakemake's own no-op on a one-rule Snakefile, and a fixed workload timed before and
after (``host_probe``), since this VM's speed follows its host from hour to hour.
"""
from __future__ import annotations

import argparse
import ast
import csv
import io
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]


@dataclass
class Job:
    rule: str
    log: str
    outputs: set[str] = field(default_factory=set)
    inputs: set[str] = field(default_factory=set)
    wall_s: float = float("nan")
    cpu_s: float = float("nan")
    rss_mb: float = float("nan")
    end: float = float("nan")

    @property
    def name(self) -> str:
        stem = Path(self.log).stem
        return self.rule if stem == self.rule else f"{self.rule}:{stem}"


def detailed_summary(workdir: Path) -> list[dict[str, str]]:
    out = subprocess.run([*SNAKEMAKE, "--detailed-summary", "--cores", "1", "--quiet"], cwd=workdir,
                         capture_output=True, text=True, check=True).stdout
    start = out.index("output_file\t")
    return list(csv.DictReader(io.StringIO(out[start:]), delimiter="\t"))


def read_jobs(workdir: Path) -> list[Job]:
    jobs: dict[tuple[str, str], Job] = {}
    for row in detailed_summary(workdir):
        if row["rule"] in ("-", "all") or not row["log-file(s)"].strip():
            continue
        key = (row["rule"], row["log-file(s)"].split(",")[0].strip())
        job = jobs.setdefault(key, Job(*key))
        job.outputs.add(row["output_file"])
        job.inputs |= {f.strip() for f in row["input-file(s)"].split(",") if f.strip() and f.strip() != "-"}
    bench = workdir / "results" / "benchmarks" / "rules"
    for job in jobs.values():
        for tsv in (bench / f"{job.rule}.tsv", bench / job.rule / f"{Path(job.log).stem}.tsv"):
            if tsv.is_file():
                with open(tsv) as f:
                    last = list(csv.DictReader(f, delimiter="\t"))[-1]
                job.wall_s, job.cpu_s = float(last["s"]), float(last["cpu_time"])
                job.rss_mb, job.end = float(last["max_rss"]), tsv.stat().st_mtime
                break
    return list(jobs.values())


def critical_path(jobs: list[Job]) -> tuple[float, list[Job]]:
    """Longest chain of dependent jobs by summed wall time (dynamic programming on the DAG)."""
    producer = {o: j for j in jobs for o in j.outputs}
    deps = {id(j): {id(producer[i]) for i in j.inputs if i in producer} - {id(j)} for j in jobs}
    by_id = {id(j): j for j in jobs}
    finish: dict[int, tuple[float, int | None]] = {}

    def visit(k: int) -> float:
        if k not in finish:
            best = max(((visit(d), d) for d in deps[k]), default=(0.0, None))
            finish[k] = (best[0] + by_id[k].wall_s, best[1])
        return finish[k][0]

    end = max(by_id, key=visit)
    path, k = [], end
    while k is not None:
        path.append(by_id[k])
        k = finish[k][1]
    return finish[end][0], path[::-1]


def report(workdir: Path, cores: int) -> None:
    jobs = [j for j in read_jobs(workdir) if j.wall_s == j.wall_s]
    if not jobs:
        sys.exit(f"pipeline.py: no benchmark files under {workdir}/results/benchmarks/rules; run snakemake first")
    start = min(j.end - j.wall_s for j in jobs)
    wall = max(j.end for j in jobs) - start
    total = sum(j.wall_s for j in jobs)
    per_rule: dict[str, list[Job]] = defaultdict(list)
    for j in jobs:
        per_rule[j.rule].append(j)
    print(f"{len(jobs)} jobs in {workdir}\n")
    print(f"{'rule':28s} {'jobs':>4s} {'wall s':>8s} {'cpu s':>8s} {'max job s':>9s}")
    for rule, js in sorted(per_rule.items(), key=lambda kv: -sum(j.wall_s for j in kv[1])):
        print(f"{rule:28s} {len(js):4d} {sum(j.wall_s for j in js):8.1f} {sum(j.cpu_s for j in js):8.1f} "
              f"{max(j.wall_s for j in js):9.1f}")
    walls = sorted(j.wall_s for j in jobs)
    print(f"\njob wall time: min {walls[0]:.2f} s, median {statistics.median(walls):.2f} s, "
          f"max {walls[-1]:.1f} s; {sum(w < 3 for w in walls)} of {len(walls)} jobs under 3 s")
    length, path = critical_path(jobs)
    print(f"sum of job wall times {total:.1f} s = {total / cores:.1f} s on {cores} cores; "
          f"first job start to last job end {wall:.1f} s; critical path {length:.1f} s")
    print(f"lower bound max(critical path, sum / cores) = {max(length, total / cores):.1f} s; "
          f"the rest ({wall - max(length, total / cores):.1f} s) is scheduling and waiting")
    print("critical path: " + " -> ".join(f"{j.name} ({j.wall_s:.1f} s)" for j in path))


def script_imports(script: Path) -> str:
    tree = ast.parse(script.read_text())
    lines = [ast.unparse(n) for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    return "\n".join(["import snakemake.script", *lines])


def timed_python(code: str, runs: int) -> float:
    best = float("inf")
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
    return best


def imports(runs: int) -> None:
    print(f"host probe: {host_probe():.3f} s (fixed workload; compare runs by it)")
    base = timed_python("pass", runs)
    smk = timed_python("import snakemake.script", runs)
    print(f"fresh interpreter {base:.3f} s; + import snakemake.script {smk:.3f} s (min of {runs})\n")
    rows = [(timed_python(script_imports(s), runs), s.stem) for s in sorted((ROOT / "workflow" / "scripts").glob("*.py"))]
    for t, name in sorted(rows, reverse=True):
        print(f"{name:28s} {t:6.3f} s")
    ts = [t for t, _ in rows]
    print(f"\n{len(ts)} scripts: start-up median {statistics.median(ts):.3f} s, min {min(ts):.3f} s, max {max(ts):.3f} s")


def _copy_tree(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for rel in filter(None, files.split("\0")):
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)


def _run(args: list[str], cwd: Path) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run([*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"pipeline.py: snakemake {' '.join(args)} failed in {cwd}:\n{proc.stderr[-3000:]}")
    return dt, proc.stdout + proc.stderr


def planned_jobs(text: str) -> dict[str, int]:
    """The 'Job stats' table of a dry run: rule -> number of jobs."""
    counts: dict[str, int] = {}
    lines = text.splitlines()
    if "Job stats:" not in lines:
        return counts
    for line in lines[lines.index("Job stats:") + 3:]:
        parts = line.split()
        if len(parts) < 2 or parts[0] == "total":
            break
        counts[parts[0]] = int(parts[1])
    return counts


def host_probe() -> float:
    """Seconds for a fixed workload (a Python loop and 2 000 eigenproblems of 21 x 21), best of 3.

    The virtual machine's speed follows its host: the same workload took 3-4x longer in some
    hours than in others. Printed before and after a measurement, it says whether two runs of
    this command are comparable."""
    import numpy as np

    a = np.random.default_rng(0).standard_normal((21, 21))
    a = a + a.T
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        acc = 0.0
        for k in range(200_000):
            acc += k * 1e-9
        for _ in range(2_000):
            np.linalg.eigvalsh(a)
        best = min(best, time.perf_counter() - t0)
    return best


def snakemake_floor(cores: int) -> float:
    """Wall time of ``snakemake --cores N`` with nothing to do on a one-rule Snakefile: what any
    no-op costs on this machine before the workflow's own parsing and DAG."""
    with tempfile.TemporaryDirectory(prefix="granular_wsl_floor_") as d:
        (Path(d) / "a.txt").write_text("a\n")
        (Path(d) / "Snakefile").write_text('rule all:\n    input: "a.txt"\n')
        _run(["--cores", str(cores), "--quiet"], Path(d))
        return min(_run(["--cores", str(cores), "--quiet"], Path(d))[0] for _ in range(3))


def loop(chain: str, cores: int, keep: bool) -> None:
    work = Path(tempfile.mkdtemp(prefix="granular_wsl_loop_"))
    probe0 = host_probe()
    try:
        _copy_tree(work)
        with open(work / "config.yaml") as f:
            cfg = yaml.safe_load(f)
        if chain not in cfg["chains"]:
            sys.exit(f"pipeline.py: --chain {chain!r} is not a chain of config.yaml ({sorted(cfg['chains'])})")
        clean, _ = _run(["--cores", str(cores), "--quiet"], work)
        noop, _ = _run(["--cores", str(cores), "--quiet"], work)
        noop2, _ = _run(["--cores", str(cores), "--quiet"], work)
        angles = list(cfg["chains"][chain]["angles_deg"])
        i = next(k for k, a in enumerate(angles) if a < 90.0)
        angles[i] = float(angles[i]) + 0.5
        overlay = work / "one_angle.yaml"
        overlay.write_text(yaml.safe_dump({"chains": {chain: {"angles_deg": angles}}}))
        _, dry = _run(["--cores", str(cores), "-n", "--configfile", "config.yaml", str(overlay.name)], work)
        plan = planned_jobs(dry)
        changed, _ = _run(["--cores", str(cores), "--quiet", "--configfile", "config.yaml", str(overlay.name)], work)
        floor = snakemake_floor(cores)
        probe1 = host_probe()
        print(f"host probe: {probe0:.3f} s before, {probe1:.3f} s after (fixed workload; compare runs by it)")
        print(f"clean run: {clean:.1f} s wall on {cores} cores")
        print(f"no-op rerun: {noop:.2f} s, again {noop2:.2f} s (Snakemake on a one-rule Snakefile: {floor:.2f} s)")
        print(f"chain {chain!r}, contact {i + 1}: {cfg['chains'][chain]['angles_deg'][i]} -> {angles[i]} deg: "
              f"{sum(v for k, v in plan.items() if k != 'all')} jobs rerun in {changed:.1f} s: "
              + ", ".join(f"{k} x{v}" for k, v in plan.items() if k != "all"))
        report(work, cores)
    finally:
        if keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    r = sub.add_parser("report")
    r.add_argument("dir", nargs="?", default=".", type=Path)
    r.add_argument("--cores", type=int, default=2)
    i = sub.add_parser("imports")
    i.add_argument("--runs", type=int, default=3)
    lp = sub.add_parser("loop")
    lp.add_argument("--chain", default="dimer")
    lp.add_argument("--cores", type=int, default=2)
    lp.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    print(f"{os.uname().nodename}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}\n")
    if a.mode == "report":
        report(a.dir.resolve(), a.cores)
    elif a.mode == "imports":
        imports(a.runs)
    else:
        loop(a.chain, a.cores, a.keep)


if __name__ == "__main__":
    main()
