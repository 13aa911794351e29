"""Why the design search uses the closed-form modal response: time per design evaluated with
granular_wsl.bloch.modal_response vs integrating the same linearised chain with
granular_wsl.integrate.simulate (DOP853), measured side by side; also their BO periods agree.

    .venv/bin/python benchmarks/bench_design_search.py
"""
import time

import numpy as np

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
chain = design_chain(DesignSpec("linear", "linear", 20e3, 19e3, graded_contacts="odd"), MAT, 100.0, BND)

t0 = time.perf_counter()
sim = simulate(chain, EXC, Model("linear", 12.5e-3), Solver("DOP853", 1e-8, 1e-8, 1e-6, max_rel_error=None), DURATION)
t_ode = time.perf_counter() - t0
r_ode = bloch.analyse(chain, EXC, sim.t, sim.u, sim.v, sim.u0)

t0 = time.perf_counter()
n_rep = 5
for _ in range(n_rep):
    t = np.arange(EXC.end_s, DURATION + 5e-7, 1e-6)
    u, v = bloch.modal_response(chain, EXC, 12.5e-3, t)
t_modal = (time.perf_counter() - t0) / n_rep
r_modal = bloch.analyse(chain, EXC, t, u, v)
print(f"DOP853 (linear contacts): {t_ode:.3f} s; modal closed form: {t_modal:.4f} s; "
      f"ratio {t_ode / t_modal:.0f}x")
print(f"BO period: DOP853 {r_ode.period.period_s * 1e3:.4f} ms, modal {r_modal.period.period_s * 1e3:.4f} ms; "
      f"range DOP853 {r_ode.loc_first}-{r_ode.loc_last}, modal {r_modal.loc_first}-{r_modal.loc_last}")
