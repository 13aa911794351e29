"""Why the design search uses the closed-form modal response: time per design evaluated with
granular_wsl.bloch.modal_response vs integrating the same linearised chain with
granular_wsl.integrate.simulate (DOP853), in interleaved rounds (benchmarks/harness.py);
also their BO periods agree.

    python benchmarks/bench_design_search.py [--rounds 3]
"""
from __future__ import annotations

import argparse

import numpy as np
from harness import host_line, interleaved

from granular_wsl.analysis import bloch
from granular_wsl.integrate import Solver, simulate
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.studies.design import DesignSpec, design_chain

MAT = Material(2187.0, 7.2e10, 0.17, 9e-3, 18e-3)
BND = Boundary(4.2e7, 1.5e8)
EXC = GaussianPulse(amplitude_m=3.8e-9, f_center_hz=18e3, fwhm_s=0.82e-3)
DURATION = 30e-3
TAU_S = 12.5e-3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    chain = design_chain(DesignSpec("linear", "linear", 20e3, 19e3, graded_contacts="odd"), MAT, 100.0, BND)
    t = np.arange(EXC.end_s, DURATION + 5e-7, 1e-6)
    solver = Solver("DOP853", 1e-8, 1e-8, 1e-6, max_rel_error=None)
    print(host_line())
    r = interleaved({"DOP853 (linear contacts)": lambda: simulate(chain, EXC, Model("linear", TAU_S), solver, DURATION),
                     "modal closed form": lambda: bloch.modal_response(chain, EXC, TAU_S, t)}, a.rounds)
    print(r.summary())
    print(f"ratio (CPU, median of per-round ratios): {r.ratio('DOP853 (linear contacts)', 'modal closed form'):.0f}x")
    sim = r.results["DOP853 (linear contacts)"]
    r_ode = bloch.analyse(chain, EXC, sim)
    r_modal = bloch.analyse(chain, EXC, bloch.Record(t, *r.results["modal closed form"]))
    print(f"BO period: DOP853 {r_ode.period.period_s * 1e3:.4f} ms, modal {r_modal.period.period_s * 1e3:.4f} ms; "
          f"range DOP853 {r_ode.loc_first}-{r_ode.loc_last}, modal {r_modal.loc_first}-{r_modal.loc_last}")


if __name__ == "__main__":
    main()
