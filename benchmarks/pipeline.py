"""Where a pipeline run spends its time: the jobs, the critical path, the per-job overhead.

    python benchmarks/pipeline.py report [DIR]       # a finished run in DIR (default: .)
    python benchmarks/pipeline.py imports [--runs 3] # start-up cost of every workflow script
    python benchmarks/pipeline.py loop [--chain dimer] [--keep]
                                                     # in a fresh copy of the working tree:
                                                     # clean run, no-op rerun, one-angle change,
                                                     # the plans of two targets, the goals
    python benchmarks/pipeline.py plans              # the jobs Fig. 3 and one scene's target plan
    python benchmarks/pipeline.py kernels            # one, two side by side, and a cached compile
    python benchmarks/pipeline.py compare A B        # every table and HDF5 file of two results/ folders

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
after (``harness.probe_workload_s``), since this VM's speed follows its host from hour to hour. Last, the
goals of issue 22 beside what was measured.

plans. ``snakemake -n`` in a fresh copy of the working tree of ``results/figures/fig3.png`` and
of one scene's target ``results/scenes/chirp.done``: the jobs and the scenes and chains they
belong to (the goal: only the chirp scene's).

kernels. Whether rule compile_kernels earns its place: in a copy of the package without numba's
cache, the wall and CPU time of one process compiling the DOP853 kernel (its first call), of two
processes doing so side by side (two jobs started together in a fresh environment), and of one
process after the cache is written.

compare. Two ``results/`` folders file by file: each CSV's data (below its ``#`` provenance lines)
byte for byte, each HDF5 dataset exactly and each attribute by value; prints what differs,
what exists on one side only, and the provenance-line changes in a summary line.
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
from harness import host_line, probe_workload_s, timed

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
    """Best wall time of ``runs`` fresh interpreters running ``code``."""
    return min(timed(subprocess.run, [sys.executable, "-c", code], check=True, cwd=ROOT)[1].wall_s
               for _ in range(runs))


def imports(runs: int) -> None:
    print(host_line())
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
    proc, t = timed(subprocess.run, [*SNAKEMAKE, *args], cwd=cwd, capture_output=True, text=True)
    dt = t.wall_s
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
    probe0 = probe_workload_s()
    try:
        _copy_tree(work)
        with open(work / "config.yaml") as f:
            cfg = yaml.safe_load(f)
        if chain not in cfg["chains"]:
            sys.exit(f"pipeline.py: --chain {chain!r} is not a chain of config.yaml ({sorted(cfg['chains'])})")
        plans_text = plan_lines(work)  # from scratch
        clean, _ = _run(["--cores", str(cores), "--quiet"], work)
        noop, _ = _run(["--cores", str(cores), "--quiet"], work)
        noop2, _ = _run(["--cores", str(cores), "--quiet"], work)
        # the first contact below 90 degrees and every contact of the same angle, 0.5 degrees more:
        # one contact of a graded chain, the cell's soft contact of a dimer (which stays the uniform
        # dimer Fig. 2a needs: config check figures.dimer_chain)
        angles = list(cfg["chains"][chain]["angles_deg"])
        i = next(k for k, a in enumerate(angles) if a < 90.0)
        angles = [float(a) + 0.5 if a == angles[i] else a for a in angles]
        overlay = work / "one_angle.yaml"
        overlay.write_text(yaml.safe_dump({"chains": {chain: {"angles_deg": angles}}}))
        _, dry = _run(["--cores", str(cores), "-n", "--configfile", "config.yaml", str(overlay.name)], work)
        plan = planned_jobs(dry)
        changed, _ = _run(["--cores", str(cores), "--quiet", "--configfile", "config.yaml", str(overlay.name)], work)
        floor = snakemake_floor(cores)
        probe1 = probe_workload_s()
        print(f"host probe: {probe0:.3f} s before, {probe1:.3f} s after (fixed workload; compare runs by it)")
        print(f"clean run: {clean:.1f} s wall on {cores} cores")
        print(f"no-op rerun: {noop:.2f} s, again {noop2:.2f} s (Snakemake on a one-rule Snakefile: {floor:.2f} s)")
        print(f"chain {chain!r}, contact {i + 1} (and those of its angle): "
              f"{cfg['chains'][chain]['angles_deg'][i]} -> {angles[i]} deg: "
              f"{sum(v for k, v in plan.items() if k != 'all')} jobs rerun in {changed:.1f} s: "
              + ", ".join(f"{k} x{v}" for k, v in plan.items() if k != "all"))
        report(work, cores)
        print()
        print("\n".join(goal_lines(clean, min(noop, noop2), changed, plan, chain, plans_text)))
    finally:
        if keep:
            print(f"kept {work}")
        else:
            shutil.rmtree(work, ignore_errors=True)


def planned_list(text: str) -> list[tuple[str, str]]:
    """(rule, wildcards) of every job a ``snakemake -n`` run lists (rule `all` left out)."""
    import re

    out = []
    for m in re.finditer(r"^(?:local)?rule (\w+):\n((?:[ \t]+.*(?:\n|$))*)", text, flags=re.M):
        if m.group(1) != "all":
            w = re.search(r"^\s+wildcards: (.*)$", m.group(2), flags=re.M)
            out.append((m.group(1), w.group(1).strip() if w else ""))
    return sorted(set(out))


PLAN_TARGETS = {"fig3": ["results/figures/fig3.png"], "scene chirp": ["results/scenes/chirp.done"]}


def plan_lines(work: Path) -> list[str]:
    lines = []
    for name, targets in PLAN_TARGETS.items():
        jobs = planned_list(_run(["-n", "--cores", "2", *targets], work)[1])
        owners = sorted({w.split("=", 1)[1] for _, w in jobs if w.startswith(("scene=", "chain="))})
        lines.append(f"{name}: {len(jobs)} jobs ({', '.join(f'{r}[{w}]' if w else r for r, w in jobs)}); "
                     f"scenes and chains: {owners}")
    return lines


def plans() -> None:
    with tempfile.TemporaryDirectory(prefix="granular_wsl_plans_") as d:
        _copy_tree(Path(d))
        print("\n".join(plan_lines(Path(d))))


_KERNEL_CALL = """
import time
t0 = time.perf_counter()
from granular_wsl.pipeline.config import problem_from_config
from granular_wsl.integrate import Solver, simulate
chain, exc, model = problem_from_config("config.yaml", "chirp").at(1e-3)
t1 = time.perf_counter()
simulate(chain, exc, model, Solver("dop853-numba", dt_sample_s=1e-6), 2e-5)
print(f"{t1 - t0:.2f} {time.perf_counter() - t1:.2f}")
"""


def _timed_processes(n: int, pythonpath: Path) -> tuple[float, float, list[str]]:
    """Wall time of ``n`` processes making the first DOP853 call side by side, their summed CPU
    time (of the children) and what each printed (import s, first call s)."""
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    c0 = os.times()
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, "-c", _KERNEL_CALL], cwd=ROOT, env=env, stdout=subprocess.PIPE, text=True)
             for _ in range(n)]
    outs = [p.communicate()[0].strip() for p in procs]
    wall = time.perf_counter() - t0
    c1 = os.times()
    return wall, (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system), outs


def kernels() -> None:
    import granular_wsl

    with tempfile.TemporaryDirectory(prefix="granular_wsl_kernels_") as d:
        pkg = Path(d) / "granular_wsl"
        shutil.copytree(Path(granular_wsl.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__"))
        rows = [("one process, cold cache", *_timed_processes(1, Path(d)))]
        shutil.rmtree(pkg)
        shutil.copytree(Path(granular_wsl.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__"))
        rows.append(("two processes side by side, cold", *_timed_processes(2, Path(d))))
        rows.append(("one process, cache written", *_timed_processes(1, Path(d))))
    print(f"{'':36s} {'wall s':>7s} {'cpu s':>7s}  (import s, first call s) per process")
    for name, wall, cpu, outs in rows:
        print(f"{name:36s} {wall:7.1f} {cpu:7.1f}  {outs}")


def _csv_data(path: Path) -> tuple[list[str], list[str]]:
    lines = path.read_text().splitlines()
    body = [ln for ln in lines if not ln.startswith("#")]
    return lines[:len(lines) - len(body)], body


_PROVENANCE_ATTRS = {"config_hash", "code_fingerprint", "package_version", "wall_time_s", "simulation_config_hash"}


def _h5_diff(a: Path, b: Path) -> list[str]:
    import h5py
    import numpy as np

    out = []
    with h5py.File(a) as ha, h5py.File(b) as hb:
        names: list[str] = []
        ha.visit(names.append)
        other: list[str] = []
        hb.visit(other.append)
        out += [f"dataset {n} only in A" for n in sorted(set(names) - set(other))]
        out += [f"dataset {n} only in B" for n in sorted(set(other) - set(names))]
        for n in sorted(set(names) & set(other)):
            if isinstance(ha[n], h5py.Dataset):
                x, y = ha[n][()], hb[n][()]
                if x.shape != y.shape or not np.array_equal(x, y, equal_nan=x.dtype.kind == "f"):
                    err = float(np.max(np.abs(x - y))) if x.shape == y.shape and x.dtype.kind == "f" else float("nan")
                    out.append(f"dataset {n} differs (max |A-B| {err:.3g})")
        for k in sorted(set(ha.attrs) | set(hb.attrs)):
            va, vb = ha.attrs.get(k), hb.attrs.get(k)
            if str(va) != str(vb):  # provenance and timing attributes by name, others with their values
                out.append(f"attr {k}" if k in _PROVENANCE_ATTRS else f"attr {k}: {str(va)[:80]!r} -> {str(vb)[:80]!r}")
    return out


def compare(a: Path, b: Path) -> None:
    files_a = {p.relative_to(a).as_posix() for p in a.rglob("*") if p.is_file()}
    files_b = {p.relative_to(b).as_posix() for p in b.rglob("*") if p.is_file()}
    skip = ("benchmarks/rules/",)  # measured times
    only_a, only_b = sorted(files_a - files_b), sorted(files_b - files_a)
    same, stamped, differ = 0, 0, []
    for rel in sorted(files_a & files_b):
        if rel.startswith(skip) or not rel.endswith((".csv", ".h5")):
            continue
        if rel.endswith(".csv"):
            (ha, da), (hb, db) = _csv_data(a / rel), _csv_data(b / rel)
            if da != db:
                n = sum(x != y for x, y in zip(da, db)) + abs(len(da) - len(db))
                differ.append(f"{rel}: {n} of {max(len(da), len(db))} data lines differ")
            else:
                same += 1
                stamped += ha != hb
        else:
            d = _h5_diff(a / rel, b / rel)
            if d:
                differ.append(f"{rel}: " + "; ".join(d))
            else:
                same += 1
    print(f"A = {a}\nB = {b}")
    print(f"{same} CSV/HDF5 files equal (CSV data byte for byte; {stamped} of them with other '#' lines)")
    for line in differ:
        print("DIFFERS  " + line)
    for rel in only_a:
        print("ONLY A   " + rel)
    for rel in only_b:
        print("ONLY B   " + rel)


GOALS = {"clean": 60.0, "noop": 2.5, "angle": 10.0}


def goal_lines(clean: float, noop: float, angle: float, angle_jobs: dict[str, int], chain: str,
               plans_text: list[str]) -> list[str]:
    return [f"goal: clean run <= {GOALS['clean']:.0f} s: {clean:.1f} s",
            f"goal: no-op <= {GOALS['noop']} s: {noop:.2f} s",
            f"goal: one angle <= {GOALS['angle']:.0f} s, only chain {chain!r}'s jobs: {angle:.1f} s, "
            + ", ".join(f"{k} x{v}" for k, v in angle_jobs.items() if k != "all"),
            *(f"goal: {t}" for t in plans_text)]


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
    sub.add_parser("plans")
    sub.add_parser("kernels")
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    a = ap.parse_args()
    print(host_line(probe=False) + "\n")
    if a.mode == "report":
        report(a.dir.resolve(), a.cores)
    elif a.mode == "imports":
        imports(a.runs)
    elif a.mode == "plans":
        plans()
    elif a.mode == "kernels":
        kernels()
    elif a.mode == "compare":
        compare(a.a.resolve(), a.b.resolve())
    else:
        loop(a.chain, a.cores, a.keep)


if __name__ == "__main__":
    main()
