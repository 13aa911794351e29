"""The one timing harness of the benchmarks: a call's wall and process CPU time, cases run in
interleaved rounds, and a host probe printed before and after.

On a shared machine the wall time follows how many cores were free and the host's speed drifts
3-4x from hour to hour, so a benchmark compares cases measured side by side: each round runs
every case once, in forward order in odd rounds and reversed in even ones (no case always runs
first, after a cold cache or a quiet moment), and a ratio is the median of the per-round ratios.
The process CPU time (all threads) is the figure a rerun on a busy machine reproduces best;
``thread_timed`` gives the calling thread's CPU time instead, for a single-threaded call in a
process whose idle worker threads (numba's, BLAS's) should not count.

    from harness import Timing, host_line, interleaved, timed
    print(host_line())
    rounds = interleaved({"scipy": run_scipy, "numba": run_numba}, rounds=3)
    print(rounds.summary()); print(rounds.ratio("scipy", "numba"))
"""
from __future__ import annotations

import os
import platform
import statistics
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Literal


@dataclass(frozen=True)
class Timing:
    """One call: wall (``time.perf_counter``) and process CPU (``time.process_time``, every
    thread) seconds."""

    wall_s: float
    cpu_s: float

    @property
    def parallelism(self) -> float:
        """CPU / wall: about the thread count when every thread had a core of its own."""
        return self.cpu_s / self.wall_s if self.wall_s > 0 else float("nan")


def timed(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, Timing]:
    """``fn(*args, **kwargs)`` and its :class:`Timing`."""
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, Timing(time.perf_counter() - w0, time.process_time() - c0)


def thread_timed(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, Timing]:
    """``fn(*args, **kwargs)`` and its :class:`Timing`, the CPU time being the calling thread's
    (``time.thread_time``)."""
    w0, c0 = time.perf_counter(), time.thread_time()
    out = fn(*args, **kwargs)
    return out, Timing(time.perf_counter() - w0, time.thread_time() - c0)


Clock = Literal["wall_s", "cpu_s"]


def spread(x: list[float], fmt: str = ".4g") -> str:
    """``median [min-max]`` of ``x``."""
    return f"{statistics.median(x):{fmt}} [{min(x):{fmt}}-{max(x):{fmt}}]"


@dataclass
class Rounds:
    """Timings of each case, one per round (round r of every case measured side by side), and
    each case's result of the last round."""

    times: dict[str, list[Timing]] = field(default_factory=dict)
    results: dict[str, Any] = field(default_factory=dict)

    def of(self, case: str, clock: Clock = "cpu_s") -> list[float]:
        return [getattr(t, clock) for t in self.times[case]]

    def best(self, case: str, clock: Clock = "cpu_s") -> float:
        return min(self.of(case, clock))

    def median(self, case: str, clock: Clock = "cpu_s") -> float:
        return statistics.median(self.of(case, clock))

    def ratio(self, slow: str, fast: str, clock: Clock = "cpu_s") -> float:
        """Median over the rounds of ``slow / fast`` measured in the same round."""
        return statistics.median(a / b for a, b in zip(self.of(slow, clock), self.of(fast, clock)))

    def summary(self, unit: float = 1.0, label: str = "s") -> str:
        """One line per case: CPU and wall, median [min-max] over the rounds (x ``unit``)."""
        width = max(map(len, self.times))
        return "\n".join(
            f"{case:{width}s}  CPU {spread([x * unit for x in self.of(case, 'cpu_s')])} {label}   "
            f"wall {spread([x * unit for x in self.of(case, 'wall_s')])} {label}"
            for case in self.times)


def interleaved(cases: dict[str, Callable[[], Any]], rounds: int = 3, warmup: bool = True) -> Rounds:
    """Run every case once per round, forward in odd rounds and reversed in even ones; with
    ``warmup`` each case runs once first, untimed (numba's cache, imports, first touch)."""
    if rounds < 1:
        raise ValueError(f"interleaved: rounds must be >= 1, got {rounds!r}")
    if warmup:
        for fn in cases.values():
            fn()
    out = Rounds({name: [] for name in cases})
    names = list(cases)
    for r in range(rounds):
        for name in (names if r % 2 == 0 else names[::-1]):
            out.results[name], t = timed(cases[name])
            out.times[name].append(t)
    return out


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; the platform's processor string elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def probe_workload_s() -> float:
    """Seconds for a fixed workload (a Python loop and 2 000 eigenproblems of 21 x 21), best of 3.

    The virtual machine's speed follows its host: the same workload took 3-4x longer in some
    hours than in others. Printed before and after a measurement, it says whether two runs of
    a benchmark are comparable."""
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


def host(probe: bool = True) -> dict[str, Any]:
    """The host a measurement ran on: node, CPU model, cores (all, and usable by this process),
    load average (1, 5, 15 min) and, with ``probe``, the fixed workload's seconds."""
    info: dict[str, Any] = {"node": platform.node(), "cpu_model": cpu_model(), "cores": os.cpu_count(),
                            "usable_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                            else os.cpu_count(), "load_average": os.getloadavg()}
    if probe:
        info["probe_s"] = probe_workload_s()
    return info


def host_line(probe: bool = True) -> str:
    """:func:`host` as one printed line."""
    h = host(probe)
    line = (f"host {h['node']}: {h['cpu_model']}, {h['usable_cores']}/{h['cores']} cores usable, "
            f"load average {' '.join(f'{x:.2f}' for x in h['load_average'])}")
    return line + (f"; probe {h['probe_s']:.3f} s (fixed workload; compare runs by it)" if probe else "")
