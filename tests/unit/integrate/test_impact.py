"""The impact excitation (``physics.Impact``: particle 1 starts with a velocity, the actuator at
rest) through every integrator, against independent answers: the exact modal solution of the
linear chain, energy conservation, SciPy's DOP853 step for step, and the solitary-wave law of a
Hertzian chain without precompression (Nesterenko: speed ~ v_m^(1/5) ~ F_m^(1/6)). The chains
are not the paper's: steel cylinders, uniform contact angle, another length and F0."""
from __future__ import annotations

import math

import numpy as np
import pytest

from granular_wsl.integrate import Save, Solver, simulate, simulate_batch
from granular_wsl.integrate.drive import EX_V1, N_EXC, excitation_params, u0_compiled
from granular_wsl.physics import (
    EXCITATIONS,
    Boundary,
    Chirp,
    Excitation,
    GaussianPulse,
    Impact,
    Material,
    Model,
    actuator_displacement,
    build_chain,
    eigenmodes,
)
from granular_wsl.physics.motion import initial_state

STEEL = Material(density=7850.0, youngs_modulus=2.0e11, poisson_ratio=0.29, radius=0.01, height=0.02)
ENDS = Boundary(k_actuator=1e8, k_wall=1e8)
UNDAMPED_LINEAR = Model(contact="linear", damping_tau_s=None)
UNDAMPED_HERTZ = Model(contact="hertz", damping_tau_s=None)


def steel_chain(n: int, f0: float = 10.0, angle: float = 60.0):
    return build_chain(f"steel{n}", [angle] * (n - 1), STEEL, f0, ENDS)


def modal_velocity(chain, v1: float, t: np.ndarray) -> np.ndarray:
    """v(t) of the undamped linear chain (Eq. 5) from u(0) = 0, v(0) = v1 e_1: the sum over the
    modes phi_k (orthonormal: equal masses) of phi_k phi_k[0] v1 cos(omega_k t)."""
    modes = eigenmodes(chain)
    om = 2 * np.pi * modes.freq_hz
    phi = modes.shapes
    return (np.cos(np.outer(t, om)) * (phi[0] * v1)) @ phi.T


def test_impact_is_registered_and_built_from_config():
    assert EXCITATIONS["impact"] is Impact
    exc = Excitation.from_config({"kind": "impact", "velocity_m_per_s": 0.02})
    assert exc == Impact(velocity_m_per_s=0.02)
    assert exc.initial_velocity_m_per_s == 0.02 and exc.end_s == 0.0 and exc.broadband and not exc.actuated
    with pytest.raises(ValueError, match="velocity_m_per_s"):
        Impact(velocity_m_per_s=-1.0)
    with pytest.raises(ValueError, match="not an excitation kind"):
        Excitation.from_config({"kind": "square"})


def test_the_actuator_stays_at_rest_and_particle_1_starts_moving():
    exc = Impact(velocity_m_per_s=0.3)
    t = np.linspace(0.0, 1e-3, 101)
    ex = excitation_params(exc)
    assert ex.shape == (N_EXC,) and ex[EX_V1] == 0.3
    assert np.array_equal(u0_compiled(t, ex), np.zeros_like(t))
    assert np.array_equal(actuator_displacement(exc, t), np.zeros_like(t))
    y0 = initial_state(steel_chain(7), exc)
    assert y0[7] == 0.3 and np.count_nonzero(y0) == 1
    for drive in (Chirp(1e-9), GaussianPulse(1e-9, 1e4)):  # the actuator drives start from rest
        assert excitation_params(drive)[EX_V1] == 0.0 and not initial_state(steel_chain(7), drive).any()


@pytest.mark.parametrize("method", ["dop853-numba", "radau-numba", "DOP853", "Radau", "yoshida4"])
def test_every_method_gives_the_modal_solution_of_the_linear_chain(method):
    chain = steel_chain(12)
    v1 = 1e-3
    solver = Solver(method=method, rtol=1e-10, dt_sample_s=1e-6,
                    fixed_step_s=2e-8 if method == "yoshida4" else None)
    sim = simulate(chain, Impact(v1), UNDAMPED_LINEAR, solver, 1e-3)
    exact = modal_velocity(chain, v1, sim.t)
    assert sim.v[0, 0] == v1 and not sim.u[0].any()
    err = np.abs(sim.v - exact).max() / np.abs(exact).max()
    assert err < 1e-6, (method, err, sim.error_estimate)
    if sim.error_estimate is not None and math.isfinite(sim.error_estimate):
        assert err < 10 * max(sim.error_estimate, 1e-9)  # the run's own estimate is not far below the truth


def test_the_compiled_dop853_steps_as_scipys_from_a_moving_start():
    chain = steel_chain(15, f0=3.0)
    exc = Impact(2e-4)
    runs = {m: simulate(chain, exc, UNDAMPED_HERTZ, Solver(method=m, rtol=1e-8, dt_sample_s=1e-6, max_rel_error=None),
                        1.5e-3, refine_gaps=False) for m in ("dop853-numba", "DOP853")}
    ours, ref = runs["dop853-numba"], runs["DOP853"]
    assert (ours.n_steps, ours.n_rhs) == (ref.n_steps, ref.n_rhs)
    assert np.abs(ours.v - ref.v).max() <= 1e-12 * np.abs(ref.v).max()


def test_energy_of_the_undamped_hertz_chain_stays_that_of_the_impact():
    chain = steel_chain(20, f0=1.0)
    v1 = 0.01
    sim = simulate(chain, Impact(v1), UNDAMPED_HERTZ, Solver(rtol=1e-10, dt_sample_s=1e-6), 1e-3, save=Save(energy=True))
    e0 = 0.5 * chain.mass * v1**2
    assert sim.energy[0].sum() == pytest.approx(e0, rel=1e-15)
    assert np.abs(sim.energy.sum(axis=1) / e0 - 1).max() < 1e-7


def test_a_batch_of_impacts_and_pulses_equals_the_single_runs():
    chain = steel_chain(10)
    excs = [Impact(1e-4), GaussianPulse(1e-10, 2e4, fwhm_s=2e-4), Impact(3e-4), Chirp(1e-10, sweep_s=8e-4, taper_s=1e-4)]
    solver = Solver(rtol=1e-9, dt_sample_s=1e-6, max_rel_error=None)
    batch = simulate_batch([chain] * 4, excs, UNDAMPED_HERTZ, solver, 1e-3, lanes=1)
    mixed = simulate_batch([chain] * 4, excs, UNDAMPED_HERTZ, solver, 1e-3, lanes=4)  # one lock-step group of all kinds
    for m, exc in enumerate(excs):
        single = simulate(chain, exc, UNDAMPED_HERTZ, solver, 1e-3)
        assert np.array_equal(batch.v[m], single.v), exc
        assert np.abs(mixed.v[m] - single.v).max() < 1e-6 * np.abs(single.v).max(), exc


def _peak(t: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(time, value) of the largest sample, refined by the parabola through it and its neighbours."""
    k = int(np.argmax(y))
    y0, y1, y2 = y[k - 1:k + 2]
    d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return float(t[k] + d * (t[1] - t[0])), float(y1 - 0.25 * (y0 - y2) * d)


def test_an_impact_launches_a_solitary_wave_with_nesterenkos_speed_law():
    """Without precompression (F0 = 1e-4 N, 1e-5 of the wave's force) the impact forms one
    solitary wave whose speed V_s grows as v_m^(1/5) and F_m^(1/6) (v_m, F_m: the wave's peak
    particle velocity and contact force; Nesterenko, Dynamics of Heterogeneous Materials, 2001,
    Sec. 1.2). Measured between particles 15 and 35 of 60, over impacts of 0.01 to 1 m/s."""
    n, i1, i2 = 60, 15, 35
    chain = steel_chain(n, f0=1e-4, angle=90.0)
    spacing = 2 * STEEL.radius - float(chain.delta.mean())
    rows = []
    for v in (0.01, 0.1, 1.0):
        c_guess = 400.0 * (v / 0.1) ** 0.2  # m/s; the record ends before the wave reaches particle ~50
        sim = simulate(chain, Impact(v), UNDAMPED_HERTZ, Solver(rtol=1e-9, dt_sample_s=1e-7),
                       (i2 + 12) * spacing / c_guess)
        (t1, _), (t2, v_m) = _peak(sim.t, sim.v[:, i1]), _peak(sim.t, sim.v[:, i2])
        assert np.abs(sim.v[:, -5:]).max() < 1e-3 * v_m  # the wave has not reached the wall
        f_m = float(sim.contact_forces(chain, UNDAMPED_HERTZ)[:, i2].max())
        assert f_m > 1e4 * chain.precompression_N
        rows.append((v_m, f_m, (i2 - i1) * spacing / (t2 - t1)))
    v_m, f_m, speed = (np.log(np.array(col)) for col in zip(*rows))
    assert np.polyfit(v_m, speed, 1)[0] == pytest.approx(1 / 5, abs=2e-3)
    assert np.polyfit(f_m, speed, 1)[0] == pytest.approx(1 / 6, abs=2e-3)
