"""Angle-tolerance nonlinear checks: one ``integrate.simulate`` per chain with SciPy's DOP853
against the batch integrator (``integrate.simulate_batch``, all chains in one call, as
``studies.monte_carlo.mc_batch`` runs them), both through ``studies.sweeps.gmsp_runs``.

The paper's chain (config.yaml) with ``--samples`` sets of contact-angle errors uniform in
+-1.25 deg (seed 0), one GMSP at each of the nominal chain's WSL frequencies per set: 3 x
``--samples`` runs, each the pulse plus the configured ring-down. Interleaved rounds
(benchmarks/harness.py), one untimed warm-up each; printed: CPU and wall per path, the median
per-round ratio, and the largest ring-down frequency difference between the paths (they
integrate the same equations: it should be << 1 Hz).

    python benchmarks/bench_sweeps.py [--samples 8] [--rounds 3]   # ~20 s per round, plus the numba compile
"""
from __future__ import annotations

import argparse

import numpy as np
import yaml
from harness import host_line, interleaved
from paper import ROOT, paper

from granular_wsl.integrate import Solver
from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.motion import Model
from granular_wsl.analysis.wsl_tracking import wsl_reference
from granular_wsl.studies.angle_errors import fold_angle
from granular_wsl.studies.sweeps import gmsp_runs, ringdown_frequency

HALF_WIDTH_DEG = 1.25


def setup(n_samples: int):
    """(chains, centre frequencies, peak particles, amplitude, model, fwhm, ring-down) of the runs."""
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    sw, pr = cfg["sweeps"], paper()
    ref = wsl_reference(pr.chain_with())
    err = np.random.default_rng(0).uniform(-HALF_WIDTH_DEG, HALF_WIDTH_DEG, (n_samples, len(pr.angles_deg)))
    angles = fold_angle(np.asarray(pr.angles_deg)[None, :] + err)
    chains = [pr.chain_with(a, f"sample{k}") for k, a in enumerate(angles) for _ in ref.labels]
    freqs = [float(f) for _ in range(n_samples) for f in ref.freq_hz]
    peaks = [p for _ in range(n_samples) for p in ref.peak_particles]
    return (chains, freqs, peaks, float(sw["angle_tolerance"]["nonlinear_amplitude_m"]),
            Model("hertz", float(cfg["damping_tau_s"])), float(sw["gmsp_fwhm_s"]), float(sw["ringdown_s"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    chains, freqs, peaks, amp, model, fwhm, ringdown = setup(a.samples)

    def path(method: str):
        solver = Solver(method, 1e-8, 1e-8, 1e-6, max_rel_error=None)
        return lambda: gmsp_runs(chains, freqs, amp, model, solver, fwhm, ringdown)

    print(host_line())
    r = interleaved({"scipy DOP853 loop": path("DOP853"), "simulate_batch": path("dop853-numba")}, a.rounds)
    n = len(chains)
    print(f"{n} runs ({a.samples} angle sets x {n // a.samples} WSLs), {a.rounds} interleaved rounds, per run:")
    print(r.summary(unit=1e3 / n, label="ms"))
    print(f"speed-up (CPU, median of per-round ratios): {r.ratio('scipy DOP853 loop', 'simulate_batch'):.1f}x; "
          f"wall {r.ratio('scipy DOP853 loop', 'simulate_batch', 'wall_s'):.1f}x")
    f = {name: np.array([ringdown_frequency(t, v, GaussianPulse(amp, f0, fwhm).end_s, f0, p)[0]
                         for (t, v, _), f0, p in zip(runs, freqs, peaks)])
         for name, (runs, _path) in r.results.items()}
    print(f"max |f_batch - f_scipy| = {np.max(np.abs(f['simulate_batch'] - f['scipy DOP853 loop'])):.3g} Hz")
    print(host_line())


if __name__ == "__main__":
    main()
