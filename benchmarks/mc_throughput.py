"""Throughput of the angle-tolerance Monte Carlo (``studies.monte_carlo.mc_batch``) on one core,
and the bytes of table it writes per chain; docs/cluster.md sizes a cluster study from these.

Paper chain (21 particles), config.yaml's physics and sweep settings (3 WSLs; GMSP of 0.82 ms
FWHM at 3.8 nm plus a 4 ms ring-down, sampled at 1 us; compiled DOP853 at rtol = atol = 1e-8),
numba on ONE thread, so every figure is per core. In each of REPEATS interleaved rounds
(benchmarks/harness.py: forward in odd rounds, reversed in even ones):
  * linear: one batch of N_LIN chains, linear WSLs only (nonlinear_every = 0);
  * nonlinear: one batch of N_NL chains, all nonlinear (nonlinear_every = 1: 3 GMSP runs per
    chain in one simulate_batch call, lanes = 1 as the study runs them); its linear part is
    subtracted with the linear round's per-chain cost;
  * lanes = 16: the same batch with lock-step groups of 16 (``sweeps.angle_tolerance.lanes``),
    what batch-size independence (lanes = 1) costs; its linear part subtracted likewise.
  * merge: the rule angle_tolerance_table's work (read the parts, concatenate, sort, summarise
    with its intervals, write the merged table) on MERGE_CHAINS chains made of copies of the
    linear table (renumbered) in parts of 2,000 chains, MERGE_REPEATS times.
Chains/s per core = chains / process CPU time (the figure a busy shared machine reproduces
best); chains/s wall is printed beside it. Bytes: the CSV ``pipeline.io.write_csv`` writes.
The first round also compiles (numba cache); it is dropped when REPEATS > 1.

    nice -n 10 python benchmarks/mc_throughput.py      # ~2 min
"""
from __future__ import annotations

import argparse
import os
import tempfile
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numba  # noqa: E402
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

import harness  # noqa: E402

from granular_wsl.analysis.wsl import WSLCriteria  # noqa: E402
from granular_wsl.integrate import Solver  # noqa: E402
from granular_wsl.physics.chain import ChainFactory  # noqa: E402
from granular_wsl.physics.excitation import GaussianPulse  # noqa: E402
from granular_wsl.physics.motion import Model  # noqa: E402
from granular_wsl.physics.params import Boundary, Material  # noqa: E402
from granular_wsl.pipeline.io import read_csv, write_csv  # noqa: E402
from granular_wsl.studies import monte_carlo as mc  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
N_LIN, N_NL, REPEATS = 400, 16, 4
MERGE_CHAINS, MERGE_REPEATS = 100_000, 3


def settings() -> dict:
    """The arguments of ``mc.mc_batch`` from config.yaml (the paper chain), but the indices and the
    nonlinear runs' ``every`` and ``lanes``."""
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    sw = cfg["sweeps"]
    factory = ChainFactory(Material.from_config(cfg["material"]), float(cfg["precompression_N"]),
                           Boundary.from_config(cfg["boundary"]), cfg["contact_law"]["eccentricity"])
    runs = mc.NonlinearRuns(0, float(sw["angle_tolerance"]["nonlinear_amplitude_m"]),
                            Model("hertz", float(cfg["damping_tau_s"])), Solver.from_config(sw["angle_tolerance"]["solver"]),
                            float(sw["gmsp_fwhm_s"]), float(sw["ringdown_s"]))
    return dict(angles_deg=cfg["chains"]["paper"]["angles_deg"], factory=factory, half_width_deg=1.25, seed=0,
                runs=runs, criteria=WSLCriteria(**cfg["wsl"]))


def batch(kw: dict, indices, every: int, lanes: int = 1):
    """One ``mc.mc_batch`` call of these settings."""
    return mc.mc_batch(kw["angles_deg"], kw["factory"], kw["half_width_deg"], kw["seed"], indices,
                       replace(kw["runs"], every=every, lanes=lanes), kw["criteria"])


def csv_bytes(table) -> int:
    with tempfile.TemporaryDirectory() as d:
        write_csv(Path(d) / "t.csv", table)
        return (Path(d) / "t.csv").stat().st_size


def merge_cost(lin) -> tuple[float, float]:
    """(wall s, CPU s) of the merge of MERGE_CHAINS chains in parts of 2,000 (module docstring)."""
    per = 2000 // N_LIN
    with tempfile.TemporaryDirectory() as d:
        parts = []
        for k in range(MERGE_CHAINS // 2000):
            part = pd.concat([lin.assign(sample=lin["sample"] + (k * per + r) * N_LIN) for r in range(per)])
            parts.append(Path(d) / f"p{k}.csv")
            write_csv(parts[-1], part)

        def merge():
            t = pd.concat([read_csv(p) for p in parts], ignore_index=True)
            t = t.sort_values(["half_width_deg", "seed", "method", "sample", "wsl"], kind="stable")
            mc.summarise_monte_carlo(t)
            write_csv(Path(d) / "merged.csv", t.reset_index(drop=True))

        _, t = harness.timed(merge)
    return t.wall_s, t.cpu_s


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    kw = settings()
    print(harness.host_line())
    print(f"numba threads {numba.get_num_threads()}; {N_LIN} linear chains, {N_NL} nonlinear chains x 3 WSL runs; "
          f"{REPEATS} rounds{' (first dropped: compile)' if REPEATS > 1 else ''}")
    rows = []
    cases = {"linear": lambda: batch(kw, range(N_LIN), 0),
             "nonlinear": lambda: batch(kw, range(N_LIN, N_LIN + N_NL), 1),
             "lanes=16": lambda: batch(kw, range(N_LIN, N_LIN + N_NL), 1, lanes=16)}
    rounds = harness.interleaved(cases, rounds=REPEATS, warmup=False)  # round 1 compiles: dropped below
    lin, both = rounds.results["linear"], rounds.results["nonlinear"]
    for r in range(REPEATS):
        (wl, cl), (wn, cn), (w16, c16) = ((rounds.times[k][r].wall_s, rounds.times[k][r].cpu_s) for k in cases)
        nl_cpu = cn - N_NL * cl / N_LIN
        nl_wall = wn - N_NL * wl / N_LIN
        c16 -= N_NL * cl / N_LIN
        rows.append((N_LIN / cl, N_LIN / wl, N_NL / nl_cpu, N_NL / nl_wall, N_NL / c16, nl_cpu / c16))
        print(f"round {r}: linear {N_LIN / cl:7.1f} chains/CPU-s ({N_LIN / wl:7.1f} /wall-s); nonlinear part "
              f"{N_NL / nl_cpu:6.2f} chains/CPU-s ({N_NL / nl_wall:6.2f} /wall-s), lanes=16 {N_NL / c16:6.2f} "
              f"chains/CPU-s (lanes=1 / lanes=16 CPU time {nl_cpu / c16:.2f})")
    print(harness.host_line())
    keep = rows[1:] if len(rows) > 1 else rows
    rng = lambda i: f"{min(k[i] for k in keep):.4g}-{max(k[i] for k in keep):.4g}"  # noqa: E731
    print(f"linear: {rng(0)} chains/s per core (CPU), {rng(1)} wall")
    print(f"nonlinear (3 GMSP runs per chain, lanes=1): {rng(2)} chains/s per core (CPU), {rng(3)} wall; "
          f"lanes=16: {rng(4)}; lanes=1/lanes=16 CPU ratio {rng(5)}")
    merges = [merge_cost(lin) for _ in range(MERGE_REPEATS)]
    print(f"merge of {MERGE_CHAINS} chains: wall {min(m[0] for m in merges):.1f}-{max(m[0] for m in merges):.1f} s, "
          f"CPU {min(m[1] for m in merges):.1f}-{max(m[1] for m in merges):.1f} s, i.e. "
          f"{min(m[1] for m in merges) * 1e6 / MERGE_CHAINS:.0f}-{max(m[1] for m in merges) * 1e6 / MERGE_CHAINS:.0f} CPU-s per 10^6 chains")
    nl_rows = both[both["method"] == "nonlinear"]
    n_t = int((max(GaussianPulse(1.0, f, kw["runs"].fwhm_s).end_s for f in nl_rows["freq_linear_hz"])
               + kw["runs"].ringdown_s) / kw["runs"].solver.dt_sample_s) + 1
    print(f"CSV bytes per chain: linear {csv_bytes(lin) / N_LIN:.0f} B (3 rows); nonlinear rows "
          f"{csv_bytes(nl_rows) / N_NL:.0f} B per nonlinear chain; simulate_batch output "
          f"{n_t} samples x 21 particles x 8 B = {n_t * 21 * 8 / 1e6:.2f} MB per run, 3 runs per nonlinear chain")

if __name__ == "__main__":
    main()
