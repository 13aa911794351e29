"""Cold and warm start of the compiled path: numba compiles on first use and caches to disk.

Runs two fresh Python processes sharing an empty NUMBA_CACHE_DIR: the first compiles (cold),
the second loads the cache (warm). Each times ``import granular_wsl.fast`` plus the first
``integrate.simulate`` of a 1 ms chirp, minus the same call once compiled.

    python benchmarks/compile_cost.py    # ~1 min cold on a busy 2-core machine
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile

CHILD = r"""
import time
from granular_wsl import integrate
from granular_wsl.integrate import compiled
from paper import paper, paper_angles, paper_problem
t0 = time.perf_counter()
chain, exc, model = paper_problem(1e-3)
t1 = time.perf_counter()
s = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-8, 1e-8), 1e-3)
t2 = time.perf_counter()
s = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-8, 1e-8), 1e-3)
t3 = time.perf_counter()
f.simulate_batch([chain] * 2, [exc] * 2, model, integrate.Solver("dop853-numba"), 1e-3)
t4 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1 - (t3 - t2):.3f} {t4 - t3:.3f}")
"""


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        for label in ("cold", "warm"):
            out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True)
            imp, first, batch = (float(x) for x in out.stdout.split())
            print(f"{label}: import {imp:.2f} s, first single-chain call overhead {first:.2f} s, "
                  f"first batch call {batch:.2f} s")


if __name__ == "__main__":
    main()
