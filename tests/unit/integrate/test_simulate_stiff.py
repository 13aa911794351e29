"""The library's front door runs the pipeline's stiffness test: an explicit method asked for on a
stiff chain is refused with the fix, and ``auto`` routes it to the compiled Radau IIA."""
from __future__ import annotations

import pytest

from granular_wsl.integrate import Solver, simulate
from granular_wsl.integrate.base import SimulationError
from granular_wsl.physics.chain import build_chain
from granular_wsl.physics.excitation import Chirp, with_amplitude
from granular_wsl.physics.motion import Model
from granular_wsl.physics.params import Boundary


def _problem(config, material, k_wall=None, tau=None):
    b = dict(config["boundary"])
    if k_wall is not None:
        b["k_wall_N_per_m"] = k_wall
    chain = build_chain("paper", config["chains"]["paper"]["angles_deg"], material,
                        config["precompression_N"], Boundary.from_config(b))
    exc = with_amplitude(Chirp(1.0, 5e3, 30e3, 2e-3), 3.8e-9)
    return chain, exc, Model("hertz", tau if tau is not None else config["damping_tau_s"])


@pytest.mark.parametrize("case", [{"k_wall": 1e12}, {"tau": 1e-8}], ids=["k_wall_1e12", "tau_1e-8"])
def test_explicit_method_on_stiff_chain_raises_with_the_fix(config, material, case) -> None:
    chain, exc, model = _problem(config, material, **case)
    with pytest.raises(SimulationError) as err:
        simulate(chain, exc, model, Solver("dop853-numba", 1e-8, 1e-8, 1e-6), 2e-3)
    msg = str(err.value)
    assert "stiff" in msg and "'radau-numba'" in msg and "'auto'" in msg, msg


def test_explicit_method_on_the_shipped_chain_runs_as_asked(config, material) -> None:
    chain, exc, model = _problem(config, material)
    # a target this run meets (its error is ~2.5e-6), so that nothing is refined: the run as asked
    sim = simulate(chain, exc, model, Solver("DOP853", 1e-6, 1e-9, 1e-5, max_rel_error=1e-4), 2e-4)
    assert sim.solver == "scipy.DOP853" and sim.routing == "as requested"


def test_auto_routes_a_stiff_chain_to_radau(config, material) -> None:
    chain, exc, model = _problem(config, material, k_wall=1e12)
    sim = simulate(chain, exc, model, Solver("auto", 1e-6, 1e-9, 1e-5), 2e-4)
    assert sim.solver == "radau-numba", sim.routing
    assert sim.routing.startswith("auto: stiff"), sim.routing
