"""Property: no simulation whose true error exceeds its target comes back without a failure.

Random valid user systems (tests/helpers/systems.py: six materials, N up to 200, F0 over six
decades, angles, end springs, chirp or GMSP, drives from linear to open contacts, damping,
contact model, method, tolerance and target), seeded and reproducible. Each run of
``integrate.simulate`` either raises SimulationError naming the fix, or returns a trajectory whose
stored estimate meets its target and whose true error, against an independent tight run (the
compiled DOP853 at rtol 1e-13, or the compiled Radau IIA at 1e-12 on a stiff problem), does too.
A run that disagrees with a reference that is not converged itself (its difference to the run 10x
looser exceeds a tenth of the target: gap dynamics too sensitive for point-wise accuracy) cannot
be judged; such systems are counted and must stay rare.

The fast subset runs in the fast suite; the slow sample prints the distribution of
true error / estimate (``pytest -s``)."""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pytest
from helpers.systems import System, random_system

from granular_wsl.analysis.errors import rel_velocity_error
from granular_wsl.integrate import SimulationError, simulate
from granular_wsl.integrate.stiffness import stiffness_info


@dataclass(frozen=True)
class Verdict:
    system: System
    failed: str | None  # the SimulationError's message
    true: float  # error of the returned run against the reference (NaN if failed or not judged)
    estimate: float
    reference_bound: float


def judge(s: System) -> Verdict:
    try:
        sim = simulate(s.chain, s.exc, s.model, s.solver, s.duration_s)
    except SimulationError as err:
        return Verdict(s, str(err), np.nan, np.nan, np.nan)
    stiff = stiffness_info(s.chain, s.model, s.exc, 1e-12).stiff
    method, tight = ("radau-numba", 1e-12) if stiff else ("dop853-numba", 1e-13)
    ref, ref10 = (simulate(s.chain, s.exc, s.model, replace(s.solver, method=method, rtol=r, atol=r, fixed_step_s=None,
                                                            max_rel_error=None), s.duration_s, allow_stiff=True)
                  for r in (tight, 10 * tight))
    if not np.abs(ref.v).max() > 0:
        return Verdict(s, None, 0.0, sim.error_estimate, 0.0)
    return Verdict(s, None, rel_velocity_error(sim.v, ref.v), sim.error_estimate, rel_velocity_error(ref10.v, ref.v))


def check(v: Verdict) -> bool:
    """The property for one system; False: the run disagrees with a reference that cannot judge it
    (counted by the caller)."""
    target = v.system.solver.max_rel_error
    if v.failed is not None:
        assert "Fix:" in v.failed, v.failed
        return True
    assert v.estimate <= target, v.system.description
    if v.true <= target:  # agrees with the tightest run: whatever that run's own error
        return True
    if v.reference_bound > 0.1 * target:
        return False
    assert v.true <= target + v.reference_bound, (v.true, v.estimate, v.system.description)
    return True


FAST = dict(max_particles=30, max_duration_s=2e-3, scipy_methods=("DOP853",), scipy_max_particles=6)
FAST_SYSTEMS = [random_system(np.random.default_rng([21, i]), **FAST) for i in range(12)]


@pytest.mark.parametrize("system", FAST_SYSTEMS, ids=[f"system{i}" for i in range(len(FAST_SYSTEMS))])
def test_no_run_over_its_target_without_a_failure(system):
    assert check(judge(system)), f"reference not converged: {system.description}"


@pytest.mark.slow
def test_no_run_over_its_target_without_a_failure_large_sample():
    rng = np.random.default_rng(2021)
    systems = [random_system(rng, max_particles=200, max_duration_s=10e-3,
                             scipy_methods=("DOP853", "RK45", "LSODA", "Radau")) for _ in range(120)]
    verdicts = [judge(s) for s in systems]
    judged = [check(v) for v in verdicts]
    assert sum(judged) >= 0.9 * len(verdicts), f"only {sum(judged)} of {len(verdicts)} systems could be judged"
    ratios = [v.true / v.estimate for v in verdicts
              if v.failed is None and v.estimate > 0 and v.true > 10 * v.reference_bound]
    q = np.quantile(ratios, [0, 0.05, 0.5, 0.95, 1])
    print(f"\n{len(verdicts)} systems, {sum(v.failed is not None for v in verdicts)} failed with the fix, "
          f"{len(ratios)} ratios true/estimate: min {q[0]:.3g}, 5% {q[1]:.3g}, median {q[2]:.3g}, "
          f"95% {q[3]:.3g}, max {q[4]:.3g}")
