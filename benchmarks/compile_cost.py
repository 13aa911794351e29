"""Cold and warm start of the compiled integrators: numba compiles on first use and caches to disk.

Two fresh Python processes share an empty NUMBA_CACHE_DIR: the first compiles every kernel
(cold), the second loads the cache (warm). Each calls ``integrate.warm.warm_up`` (the pipeline's
rule compile_kernels) on the paper's chain, one kernel after the other, and prints the first
call of each: compile (or cache load) plus a 20 us run; the host (benchmarks/harness.py) before
and after.

    python benchmarks/compile_cost.py    # ~30 s cold on a quiet 2-core machine
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from harness import host_line

HERE = Path(__file__).resolve().parent
CHILD = r"""
import json, time
t0 = time.perf_counter()
from granular_wsl.integrate.warm import KERNEL_GROUPS, warm_up
from paper import paper_problem
t_import = time.perf_counter() - t0
chain, exc, model = paper_problem(1e-3)
rows = warm_up(tuple(k for g in KERNEL_GROUPS.values() for k in g), chain, exc, model, 2e-5)
print(json.dumps({"import_s": t_import, "rows": rows}))
"""


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()
    print(host_line())
    with tempfile.TemporaryDirectory(prefix="numba_cache_") as d:
        env = dict(os.environ, NUMBA_CACHE_DIR=d)
        for label in ("cold", "warm"):
            out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True,
                                 check=True, cwd=HERE).stdout
            res = json.loads(out.strip().splitlines()[-1])
            kernels = ", ".join(f"{r['kernel']} {r['first_call_s']:.2f} s" for r in res["rows"])
            total = sum(r["first_call_s"] for r in res["rows"])
            print(f"{label}: import {res['import_s']:.2f} s; first calls: {kernels}; total {total:.1f} s")
    print(host_line())


if __name__ == "__main__":
    main()
