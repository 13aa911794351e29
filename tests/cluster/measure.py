"""Throughput of the angle-tolerance sweep on this machine, locally and through SLURM, and the
per-job overhead of a SLURM job (docs/cluster.md quotes its output).

    tests/cluster/local_slurm.sh start             # as root, once
    python tests/cluster/measure.py --points 4     # ~5 min on 2 loaded cores
    python tests/cluster/measure.py --points 4 --batch-size 2000 --nonlinear-every 100

Three runs, each in its own copy of the workflow (shipped config.yaml + an overlay giving
`--points` batches of the angle-tolerance Monte Carlo, `--batch-size` mis-set chains each, every
`--nonlinear-every`-th also nonlinear; default 250 and 250, the default config's batches):
  1. local, `--cores 1`: the points one after another on one core;
  2. SLURM, `--profile profiles/slurm --workflow-profile tests/cluster/profile`: the points in one
     group job (1 CPU), so the same work on one core plus SLURM's and Snakemake's overheads;
  3. SLURM, one contact_law job: the overhead of a single SLURM job.
Work = the rules' own benchmark files (`s`: the job's script, from the job's Snakemake).
Overhead of a SLURM job = (EndTime - SubmitTime) from `scontrol show job` minus the work it did;
"seen" adds the time until the submitting Snakemake notices the end (its status checks).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from wfcopy import ROOT, SNAKEMAKE, workflow_copy  # noqa: E402

PROFILE = ["--profile", str(ROOT / "profiles" / "slurm"),
           "--workflow-profile", str(ROOT / "tests" / "cluster" / "profile")]


def run(wd: Path, *args: str) -> tuple[float, str]:
    t0 = time.monotonic()
    p = subprocess.run([*SNAKEMAKE, *args], cwd=wd, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        sys.exit(f"snakemake failed in {wd}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return wall, p.stdout + p.stderr


def bench_s(wd: Path, pattern: str, column: str = "s") -> list[float]:
    out = []
    for f in sorted((wd / "results" / "benchmarks" / "rules").glob(pattern)):
        head, row = f.read_text().splitlines()[:2]
        out.append(float(row.split("\t")[head.split("\t").index(column)]))
    return out


def slurm_times(out: str) -> list[dict[str, float]]:
    """Submit/start/end (s since epoch) of every SLURM job a run reports submitting."""
    import re
    rows = []
    for jid in re.findall(r"submitted with SLURM jobid (\d+)", out):
        info = subprocess.run(["scontrol", "show", "job", jid], capture_output=True, text=True).stdout
        t = {k: datetime.fromisoformat(re.search(rf"{k}=(\S+)", info).group(1)).timestamp()
             for k in ("SubmitTime", "StartTime", "EndTime")}
        rows.append({"id": jid, **t})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--batch-size", type=int, default=250)
    ap.add_argument("--nonlinear-every", type=int, default=250)
    args = ap.parse_args()
    n, size = args.points, args.batch_size
    overlay = {"sweeps": {"angle_tolerance": {"default": {
        "half_widths_deg": [1.25], "seed": 0, "n_samples": size * n, "batch_size": size,
        "nonlinear_every": args.nonlinear_every}}}}
    targets = [f"results/sweeps/angle_tolerance/half_width_deg~1.25_batch~{b}.csv" for b in range(n)]
    base = Path(tempfile.mkdtemp(prefix="granular_wsl_measure_"))
    (base / "overlay.yaml").write_text(yaml.safe_dump(overlay))
    conf = ["--configfile", str(base / "overlay.yaml")]
    shipped = (ROOT / "config.yaml").read_text()
    chains = size * n

    wd = workflow_copy(base / "local", shipped)
    wall_local, _ = run(wd, *targets, "--cores", "1", *conf)
    work_local = bench_s(wd, "sweep_angle_tolerance/*.tsv")
    cpu_local = bench_s(wd, "sweep_angle_tolerance/*.tsv", "cpu_time")
    sizes = [(wd / t).stat().st_size for t in targets]
    n_files = sum(1 for p in wd.rglob("*batch~0*") if p.is_file())

    wd = workflow_copy(base / "slurm", shipped)
    wall_slurm, out = run(wd, *targets, *PROFILE, *conf)
    work_slurm = bench_s(wd, "sweep_angle_tolerance/*.tsv")
    cpu_slurm = bench_s(wd, "sweep_angle_tolerance/*.tsv", "cpu_time")
    jobs = slurm_times(out)

    wd = workflow_copy(base / "single", shipped)
    wall_single, out1 = run(wd, "results/tables/contact_law.csv", *PROFILE, *conf)
    work_single = bench_s(wd, "contact_law.tsv")[0]
    job1 = slurm_times(out1)[0]

    print(f"machine: {subprocess.run(['nproc'], capture_output=True, text=True).stdout.strip()} cores, "
          f"load {Path('/proc/loadavg').read_text().split()[0]}; {n} points x {size} chains "
          f"(nonlinear every {args.nonlinear_every})")
    print(f"local --cores 1: wall {wall_local:.1f} s, work {sum(work_local):.1f} s "
          f"({min(work_local):.1f}-{max(work_local):.1f} s per point), {chains / wall_local:.2f} chains/s per core; "
          f"CPU {sum(cpu_local):.1f} s ({min(cpu_local):.1f}-{max(cpu_local):.1f} per point): {chains / sum(cpu_local):.1f} chains/CPU-s")
    print(f"SLURM, {len(jobs)} SLURM job(s) of 1 CPU: wall {wall_slurm:.1f} s, work {sum(work_slurm):.1f} s, "
          f"{chains / wall_slurm:.2f} chains/s per core; CPU {sum(cpu_slurm):.1f} s: {chains / sum(cpu_slurm):.1f} chains/CPU-s; "
          f"{len(jobs)} sbatch call(s)")
    for j in jobs:
        span = j["EndTime"] - j["SubmitTime"]
        print(f"  job {j['id']}: queued {j['StartTime'] - j['SubmitTime']:.0f} s, ran {j['EndTime'] - j['StartTime']:.0f} s; "
              f"overhead (submit->end minus work) {span - sum(work_slurm):.0f} s = {(span - sum(work_slurm)) / n:.1f} s per point")
    span1 = job1["EndTime"] - job1["SubmitTime"]
    print(f"single contact_law job {job1['id']}: work {work_single:.1f} s, submit->end {span1:.0f} s, "
          f"overhead {span1 - work_single:.0f} s; Snakemake run wall {wall_single:.1f} s")
    print(f"output per point: {sum(sizes) / n / 1e3:.1f} kB of CSV = {sum(sizes) / chains:.0f} B per chain; "
          f"{n_files} files per point (table, log, benchmark)")
    print(f"copies kept in {base}")


if __name__ == "__main__":
    main()
