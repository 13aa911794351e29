"""The DOP853 kernel compiled per (chain length, lane count): the same numbers as the kernel it
replaced, what ``Save`` stores, output memory reused safely, the drive's kind codes, the
finiteness check folded into the kernel's status, and the cached stiffness test."""
from __future__ import annotations

import functools
import math
import os

import numpy as np
import pytest
from helpers.paper import paper_problem
from kernel_cases import (
    DURATION,
    KERNEL_ONLY,
    REFERENCE,
    SUBSAMPLE,
    batch_problem,
    digest,
    runs,
    single_cases,
)
from wfcopy import start_early

from granular_wsl import integrate
from granular_wsl.integrate import (
    _dop853_kernel,
    _dop853_workspace,
    base,
    compiled,
    dop853,
    drive,
    stiffness,
)
from granular_wsl.physics import energy, motion
from granular_wsl.physics.excitation import Chirp, GaussianPulse, with_amplitude
from granular_wsl.physics.linear import eigenmodes

SOLVER = integrate.Solver("dop853-numba", 1e-8, 1e-8, **KERNEL_ONLY)  # the kernel alone: no estimate, no refinement
POLICY = integrate.Solver("dop853-numba", 1e-8, 1e-8)  # the default accuracy policy (max_rel_error 1e-6)


@pytest.fixture(scope="module")
def current_runs():
    return runs()


@pytest.fixture(scope="module")
def reference():
    with np.load(REFERENCE) as f:
        return {k: f[k] for k in f.files}


#: how far a sample may move between hosts: the reference was written on an AVX2 host; the same
#: code compiled for another instruction set (numba compiles for the host CPU) and another libm's
#: sin/exp round differently (measured: 3.3e-13-3.7e-13 relative on an AVX-512 AMD EPYC host, the
#: same steps); bit for bit on a host like the reference's (``_same_host_class``)
CROSS_HOST_RTOL = 1e-12


def _same_host_class() -> bool:
    """The host compiles as the reference's did: x86-64 with AVX2 and FMA, without AVX-512."""
    import llvmlite.binding as llvm

    f = llvm.get_host_cpu_features()
    return bool(f.get("avx2") and f.get("fma") and not f.get("avx512f"))


@pytest.mark.parametrize("name", ["paper", "paper_rtol1e-5", "linear", "undamped", "gmsp", "strong", "weak_F0",
                                  "batch_lanes1", "batch_lanes4"])
def test_kernel_gives_the_numbers_of_the_kernel_it_replaced(current_runs, reference, name):
    # the same steps, and every sample of u and v as the kernel of commit 265c707
    # (tests/unit/integrate/kernel_cases.py wrote the file with it): bit for bit (sha256 of the
    # arrays) on a host of the reference's class, within CROSS_HOST_RTOL of the stored samples elsewhere
    run = current_runs[name]
    same_steps = np.array_equal(run["steps"], reference[f"{name}/steps"])
    if not same_steps and not _same_host_class() and name in ("strong", "weak_F0"):
        # contacts open in these two: a rounding difference tips an accept/reject decision and the
        # two hosts take other steps (measured: 337 against 336, 102 against 105 on AVX-512), so
        # the runs differ by their integration errors: each within 3x the larger of the two
        # errors, measured against the same case at rtol = 1e-12 on this host
        chain, exc, model, _ = single_cases()[name]
        tight = integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-12, 1e-12, **KERNEL_ONLY),
                                   DURATION).v[::SUBSAMPLE]
        scale = np.max(np.abs(tight))
        errs = [np.max(np.abs(x - tight)) / scale for x in (run["v"], reference[f"{name}/v"])]
        diff = np.max(np.abs(run["v"] - reference[f"{name}/v"])) / scale
        assert diff <= 3 * max(errs), f"{name}: v differs from the reference by {diff:.2e}, errors {errs}"
        return
    assert same_steps, f"{name}: steps {run['steps']} against the reference's {reference[f'{name}/steps']}"
    for var in ("u", "v"):
        if f"{name}/{var}_sha" not in reference:
            continue
        ref = reference[f"{name}/{var}"]
        diff = np.max(np.abs(run[var] - ref)) / np.max(np.abs(ref))  # the size of a difference, if any
        assert diff <= CROSS_HOST_RTOL, f"{name}: {var} differs by {diff:.2e} relative"
        if _same_host_class():
            assert run[f"{var}_sha"] == str(reference[f"{name}/{var}_sha"]), f"{name}: {var} differs by {diff:.2e} relative"


def test_the_reference_samples_are_the_runs_outputs(current_runs, reference):
    # the stored samples are every SUBSAMPLE-th row of the hashed arrays (so a failure above
    # reports the right size)
    chain, exc, model = paper_problem(2e-3)
    sim = integrate.simulate(chain, exc, model, SOLVER, 2e-3)
    if _same_host_class():
        assert digest(sim.v) == str(reference["paper/v_sha"])
        np.testing.assert_array_equal(sim.v[::SUBSAMPLE], reference["paper/v"])
    else:
        np.testing.assert_allclose(sim.v[::SUBSAMPLE], reference["paper/v"], rtol=0,
                                   atol=CROSS_HOST_RTOL * np.max(np.abs(reference["paper/v"])))


# ----------------------------------------------------------------------------------------------
# Save
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def full_run():
    chain, exc, model = paper_problem(2e-3)
    return chain, exc, model, integrate.simulate(chain, exc, model, SOLVER, 2e-3)


def test_every_kth_sample_is_the_full_run_decimated(full_run):
    # the steps do not depend on which samples are kept: the kept ones equal the full grid's
    # bit for bit, and so do the drive record and the wall force
    chain, exc, model, full = full_run
    sim = integrate.simulate(chain, exc, model, SOLVER, 2e-3, save=integrate.Save(every=7))
    for name in ("t", "u", "v", "u0", "f_wall"):
        np.testing.assert_array_equal(getattr(sim, name), getattr(full, name)[::7], err_msg=name)
    assert (sim.n_steps, sim.extra["n_rejected"]) == (full.n_steps, full.extra["n_rejected"])
    assert sim.extra["contacts_open_fraction"] == full.extra["contacts_open_fraction"]


def test_particles_and_variables_are_the_full_runs_columns(full_run):
    chain, exc, model, full = full_run
    save = integrate.Save(particles=(3, 0, 20), variables=("v",))
    sim = integrate.simulate(chain, exc, model, SOLVER, 2e-3, save=save)
    np.testing.assert_array_equal(sim.v, full.v[:, [3, 0, 20]])
    assert sim.u.shape == (full.t.size, 0)
    np.testing.assert_array_equal(sim.particles, [3, 0, 20])
    np.testing.assert_array_equal(sim.f_wall, full.f_wall)  # the last particle's u is kept for it
    u_only = integrate.simulate(chain, exc, model, SOLVER, 2e-3, save=integrate.Save(particles=range(4, 9), variables="u"))
    np.testing.assert_array_equal(u_only.u, full.u[:, 4:9])
    assert u_only.v.shape == (full.t.size, 0)


@pytest.mark.parametrize("case", ["paper", "linear undamped", "other material and drive"])
def test_energy_per_particle_sums_to_the_energy_of_the_run(case):
    # on the fly (no u, v stored) against physics.energy.energy of the full run: the split
    # over the particles adds up to H(t); the series of the contact potential and
    # expm1/log1p agree to rounding, and H is a sum of 21 + 22 positive terms (1e-12 relative)
    chain, exc, model = paper_problem(2e-3)
    if case == "linear undamped":
        model = motion.Model("linear", None)
    elif case == "other material and drive":
        chain = chain.with_(mass=2.5 * chain.mass, precompression_N=40.0, k_wall=3e7)
        exc = GaussianPulse(8e-9, 15e3, 0.4e-3)
    full = integrate.simulate(chain, exc, model, SOLVER, 2e-3)
    sim = integrate.simulate(chain, exc, model, SOLVER, 2e-3, save=integrate.Save(variables=(), every=4, energy=True))
    assert sim.u.shape[1] == sim.v.shape[1] == 0 and sim.energy.shape == (sim.t.size, chain.n_particles)
    H = energy(chain, model, full.u[::4], full.v[::4], full.u0[::4])
    assert np.max(np.abs(sim.energy.sum(axis=1) - H)) <= 1e-12 * np.max(H)
    # the same split computed afterwards from u and v (what other methods' runs get)
    post = base.particle_energy(chain, model, full.u[::4], full.v[::4], full.u0[::4])
    assert np.max(np.abs(post - sim.energy)) <= 1e-12 * np.max(H)


def test_other_methods_runs_are_cut_down_to_the_save():
    chain, exc, model = paper_problem(1e-3)
    solver = integrate.Solver("RK45", 1e-6, 1e-6)
    full = integrate.simulate(chain, exc, model, solver, 0.3e-3)
    save = integrate.Save(particles=(1, 19), every=3, energy=True)
    sim = integrate.simulate(chain, exc, model, solver, 0.3e-3, save=save)
    np.testing.assert_array_equal(sim.v, full.v[::3][:, [1, 19]])
    np.testing.assert_array_equal(sim.u, full.u[::3][:, [1, 19]])
    np.testing.assert_array_equal(sim.t, full.t[::3])
    H = energy(chain, model, full.u[::3], full.v[::3], full.u0[::3])
    assert np.max(np.abs(sim.energy.sum(axis=1) - H)) <= 1e-12 * np.max(H)


@pytest.mark.parametrize("lanes", [1, 4])
def test_batch_save_equals_the_batch_columns_and_the_single_runs(lanes):
    chains, excs, model = batch_problem()
    full = integrate.simulate_batch(chains, excs, model, SOLVER, 2e-3, lanes=lanes)
    save = integrate.Save(particles=(2, 5, 20), variables=("u", "v"), every=5, energy=True)
    res = integrate.simulate_batch(chains, excs, model, SOLVER, 2e-3, lanes=lanes, save=save)
    assert isinstance(res, integrate.SavedBatch)
    np.testing.assert_array_equal(res.v, full.v[:, ::5][:, :, [2, 5, 20]])
    np.testing.assert_array_equal(res.t, full.t[::5])
    np.testing.assert_array_equal(res.n_steps, full.n_steps)
    for m in range(len(chains)):
        single = integrate.simulate(chains[m], excs[m], model, SOLVER, 2e-3, save=save)
        if lanes == 1:  # independent steps: the single-chain run bit for bit
            np.testing.assert_array_equal(res.u[m], single.u)
            np.testing.assert_array_equal(res.energy[m], single.energy)
        else:  # lock-step groups take other steps: the two agree within the tolerance (rtol 1e-8: ~3e-7)
            assert np.max(np.abs(res.u[m] - single.u)) <= 1e-6 * np.max(np.abs(single.u))
    only_v = integrate.simulate_batch(chains, excs, model, SOLVER, 2e-3, lanes=lanes, record=[4])
    assert type(only_v) is integrate.BatchResult
    np.testing.assert_array_equal(only_v.v, full.v[:, :, [4]])


# ----------------------------------------------------------------------------------------------
# Save under the accuracy policy: the estimate is the whole run's, the values the accepted run's
# ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", ["paper", "refined", "linear", "contacts open"])
def test_a_saved_run_carries_the_estimate_and_values_of_the_whole_run(case):
    # the policy's runs store every particle's v on every sample whatever save keeps, so the
    # estimate, the refinements and the kept values equal those of the call without save= bit
    # for bit; the energy is the accepted (refined) run's: its sum is physics.energy.energy of
    # that run's full u, v (1e-12 relative, as above)
    chain, exc, model = paper_problem(2e-3)
    solver = POLICY
    if case == "refined":
        solver = integrate.Solver("dop853-numba", 1e-5, 1e-5)  # its estimate ~1e-5 > 1e-6: re-run tighter
    elif case == "linear":
        model = motion.Model("linear", 12.5e-3)
    elif case == "contacts open":
        chain = chain.with_(precompression_N=1e-3)
        solver = integrate.Solver("dop853-numba", 1e-8, 1e-8, max_rel_error=math.inf)  # the gap re-run, recorded
    full = integrate.simulate(chain, exc, model, solver, 2e-3)
    save = integrate.Save(particles=(0, 7), variables="v", every=10, energy=True)
    thin = integrate.simulate(chain, exc, model, solver, 2e-3, save=save)
    for name in ("error_estimate", "error_method", "refinement", "n_refinements", "rtol", "atol",
                 "open_contact_fraction", "n_steps", "routing"):
        assert getattr(thin, name) == getattr(full, name), name
    assert math.isfinite(thin.error_estimate) and thin.error_estimate <= (solver.max_rel_error or math.inf)
    if case == "refined":
        assert thin.n_refinements >= 1 and thin.rtol < 1e-5
    if case == "contacts open":
        assert full.open_contact_fraction > 0 and "contacts open" in thin.refinement
    np.testing.assert_array_equal(thin.v, full.v[::10][:, [0, 7]])
    np.testing.assert_array_equal(thin.t, full.t[::10])
    assert thin.u.shape == (thin.t.size, 0)
    H = energy(chain, model, full.u[::10], full.v[::10], full.u0[::10])
    assert np.max(np.abs(thin.energy.sum(axis=1) - H)) <= 1e-12 * np.max(H)


def test_a_saved_batch_carries_the_estimates_of_the_whole_batch():
    chains, excs, model = batch_problem()
    full = integrate.simulate_batch(chains, excs, model, POLICY, 2e-3, lanes=4)
    save = integrate.Save(particles=(2, 20), variables=("u", "v"), every=5, energy=True)
    res = integrate.simulate_batch(chains, excs, model, POLICY, 2e-3, lanes=4, save=save)
    np.testing.assert_array_equal(res.error_estimate, full.error_estimate)
    np.testing.assert_array_equal(res.rtol, full.rtol)
    assert res.routing == full.routing and np.all(res.error_estimate <= 1e-6)
    np.testing.assert_array_equal(res.v, full.v[:, ::5][:, :, [2, 20]])
    rec = integrate.simulate_batch(chains, excs, model, POLICY, 2e-3, lanes=4, record=[20])
    np.testing.assert_array_equal(rec.error_estimate, full.error_estimate)
    np.testing.assert_array_equal(rec.v, full.v[:, :, [20]])
    for m in (0, 3):  # u and the energy of each chain's accepted run (the single-chain policy's, to the tolerance)
        single = integrate.simulate(chains[m], excs[m], model, POLICY, 2e-3)
        assert np.max(np.abs(res.u[m] - single.u[::5][:, [2, 20]])) <= 1e-6 * np.max(np.abs(single.u))
        H = energy(chains[m], model, single.u[::5], single.v[::5], single.u0[::5])
        assert np.max(np.abs(res.energy[m].sum(axis=1) - H)) <= 1e-5 * np.max(H)


@pytest.mark.parametrize("kwargs, match", [
    ({"particles": (0, 21)}, "particle 21 does not exist"),
    ({"particles": (1, 1)}, "twice"),
    ({"particles": ()}, "non-empty"),
    ({"variables": ("v", "a")}, "subset"),
    ({"every": 0}, "positive integer"),
    ({"every": 2.5}, "positive integer"),
    ({"energy": "yes"}, "True or False"),
])
def test_a_bad_save_is_refused_naming_the_key(kwargs, match):
    chain, exc, model = paper_problem(1e-3)
    with pytest.raises(ValueError, match=match):
        integrate.simulate(chain, exc, model, SOLVER, 1e-3, save=integrate.Save(**kwargs))


def test_batch_refuses_record_and_save_together():
    chains, excs, model = batch_problem()
    with pytest.raises(ValueError, match="either record= or save="):
        integrate.simulate_batch(chains, excs, model, SOLVER, 1e-3, record=[0], save=integrate.Save())


# ----------------------------------------------------------------------------------------------
# Output memory, kinds, status
# ----------------------------------------------------------------------------------------------
def test_a_returned_simulation_is_never_overwritten_by_a_later_call():
    chain, exc, model = paper_problem(1e-3)
    first = integrate.simulate(chain, exc, model, SOLVER, 1e-3)
    kept_u, kept_v = first.u.copy(), first.v.copy()
    view = first.v[:, 5]  # a view keeps the memory as much as the Simulation does
    kept_view = view.copy()
    second = integrate.simulate(chain, with_amplitude(exc, 2 * exc.amplitude_m), model, SOLVER, 1e-3)
    assert not np.shares_memory(first.v, second.v) and not np.shares_memory(first.u, second.u)
    np.testing.assert_array_equal(first.u, kept_u)
    np.testing.assert_array_equal(first.v, kept_v)
    del first
    third = integrate.simulate(chain, exc, model, SOLVER, 1e-3)
    np.testing.assert_array_equal(view, kept_view)
    assert not np.shares_memory(view, third.v) and not np.shares_memory(second.v, third.v)
    np.testing.assert_array_equal(third.v, kept_v)
    # memory nobody holds any more is reused (no fresh pages for every call)
    data = second.v.__array_interface__["data"][0]
    del second
    fourth = integrate.simulate(chain, exc, model, SOLVER, 1e-3)
    assert fourth.v.__array_interface__["data"][0] == data


def test_the_pool_keeps_a_bounded_amount_of_memory():
    pool = dop853._OutputPool(max_bytes=3 * 8000)
    held = [pool.get((1000,)) for _ in range(5)]  # all in use: five arrays, at most three kept
    assert len({id(a) for a in held}) == 5
    assert sum(a.nbytes for arrays in pool._arrays.values() for a in arrays) <= 3 * 8000
    del held
    a = pool.get((1000,))
    assert a.shape == (1000,) and any(a is b for arrays in pool._arrays.values() for b in arrays)


def test_the_drive_refuses_an_unknown_kind_code():
    chain, exc, model = paper_problem(1e-3)
    ex = drive.excitation_params(exc)
    bad = ex.copy()
    unknown = max(drive.KIND_CODES.values()) + 1.0  # no kind's code
    bad[0] = unknown
    with pytest.raises(ValueError, match="not an excitation vector of a known kind"):
        drive.u0_compiled(np.linspace(0, 1e-3, 11), bad)
    amp, _ = drive.drive_parts(1e-4, bad)
    assert math.isnan(amp)  # the scalar drive of the other kernels: NaN, never a pulse
    par, exn, _ = dop853.pack_parameters([chain] * 4, [exc] * 4, model, SOLVER, 4)  # 4 lanes, as other tests
    exn[0, 1, 0] = unknown
    k = dop853.kernel(chain.n_particles, 4)
    status = k(par[0], exn[0], 1e-3, 1e-6, 1001, 1, 1e-8, math.inf, 10**6, np.empty(0, np.int64),
               np.arange(21), np.empty((4, 1001, 0)), np.empty((4, 1001, 21)), np.empty((1, 0)),
               np.empty((1, 1, 0)), np.empty((1, 0)), np.arange(4), False)[0]
    assert status == compiled.BAD_EXCITATION
    assert "unknown excitation kind" in compiled.STATUS_TEXT[status]


def test_a_non_finite_state_stops_the_kernel_with_its_status():
    # the finiteness of states and samples is checked inside the kernel (no pass over the output)
    chain, exc, model = paper_problem(1e-3)
    par, exn, _ = dop853.pack_parameters([chain], [exc], model, SOLVER, 1)
    par = par.copy()
    par[0, _dop853_workspace.R_F0C - _dop853_workspace.R_ATOL, 3] = np.nan  # a NaN force (Chain refuses a NaN beta)
    out = np.full((1, 1001, 21), 7.0)
    res = dop853.kernel(21, 1)(par[0], exn[0], 1e-3, 1e-6, 1001, 1, 1e-8, math.inf, 10**6, np.arange(21),
                               np.arange(21), out, out.copy(), np.empty((1, 1001)), np.empty((1, 1001, 0)),
                               np.empty((1, 0)), np.zeros(1, np.int64), True)
    assert res[0] == compiled.NON_FINITE and res[1] == 0


def test_open_contacts_are_counted_on_the_full_grid():
    # the kernel's count is physics.motion.contacts_open_fraction of the full u, whatever is saved
    chain, exc, model = paper_problem(2e-3)
    weak = chain.with_(precompression_N=1e-3)
    full = integrate.simulate(weak, exc, model, SOLVER, 2e-3)
    frac = motion.contacts_open_fraction(weak, full.u)
    assert frac > 0.01 and full.extra["contacts_open_fraction"] == frac
    thin = integrate.simulate(weak, exc, model, SOLVER, 2e-3, save=integrate.Save(particles=(0,), variables="v", every=10))
    assert thin.extra["contacts_open_fraction"] == frac
    auto = integrate.simulate(weak, exc, model, integrate.Solver("auto", 1e-8, 1e-8, max_rel_error=math.inf), 2e-3,
                              save=integrate.Save(particles=(0,), variables="v", every=10))
    assert "contacts open" in auto.routing and auto.rtol == pytest.approx(1e-10)


def test_a_kernels_cache_key_holds_numbers_only():
    # numba keys a cached closure by its code and what its cells hold: integers are the same in
    # every process (a dispatcher in a cell would not be, and every process would recompile)
    k = _dop853_kernel._group_kernel(1)
    assert all(isinstance(c.cell_contents, int) for c in k.py_func.__closure__)
    assert _dop853_kernel._group_kernel(1) is k and _dop853_kernel._group_kernel(2) is not k


def test_one_compilation_serves_every_chain_length():
    # the chain length is an argument of the compiled kernel, not a constant: a chain of another
    # length runs the kernel already compiled (a new length would otherwise cost 30-40 s of
    # compilation); its numbers are those of its own length (the bit-for-bit cases above)
    chain, exc, model = paper_problem(1e-3)
    solver = integrate.Solver("dop853-numba", 1e-8, 1e-8, max_rel_error=None)
    integrate.simulate(chain, exc, model, solver, 1e-3)
    group = _dop853_kernel._group_kernel(1)
    compiled_before = len(group.signatures)
    import yaml
    from conftest import ROOT

    from granular_wsl.physics.chain import build_chain
    from granular_wsl.physics.params import Boundary, Material

    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    other = build_chain("other", [90.0, 40.0] * 6 + [90.0], Material.from_config(cfg["material"]), 100.0,
                        Boundary.from_config(cfg["boundary"]), "approx")
    assert other.n_particles != chain.n_particles
    sim = integrate.simulate(other, exc, model, solver, 1e-3)
    assert sim.v.shape[1] == other.n_particles and np.isfinite(sim.v).all()
    assert len(group.signatures) == compiled_before


# ----------------------------------------------------------------------------------------------
# The stiffness test on cached eigenvalues
# ----------------------------------------------------------------------------------------------
def test_the_cached_spectrum_is_the_chains():
    chain, exc, model = paper_problem(1e-3)
    other = chain.with_(k_wall=3e8, precompression_N=55.0)
    for c in (chain, other):
        np.testing.assert_allclose(stiffness.linear_omegas(c), 2 * np.pi * eigenmodes(c).freq_hz, rtol=1e-12)
        assert stiffness.cached_velocity_scale(c, exc) == motion.velocity_scale(c, exc)  # the same bisection
    assert stiffness.linear_omegas(other)[-1] != stiffness.linear_omegas(chain)[-1]
    info = stiffness.stiffness_info(chain, model, exc, 1e-8)
    assert stiffness.stiffness_info(chain, model, exc, 1e-8) is info  # once per (chain, model, drive, rtol)
    assert stiffness.stiffness_info(chain, model, Chirp(exc.amplitude_m, 5e3, 60e3, 1e-3, 0.1e-3), 1e-8) is not info


def test_the_batch_warm_up_compiles_its_lane_count():
    # rule compile_kernels' batch group (integrate.warm): the kernel of the Monte Carlo's lane count;
    # one lane is the single-chain kernel (the explicit group's), refused here with the fix
    from granular_wsl.integrate import _dop853_kernel
    from granular_wsl.integrate.warm import BATCH_KERNEL, KERNEL_GROUPS, warm_up

    chain, exc, model = paper_problem(1e-3)
    assert KERNEL_GROUPS["batch"] == (BATCH_KERNEL,) and BATCH_KERNEL not in KERNEL_GROUPS["explicit"]
    with pytest.raises(ValueError, match="lanes=1 .*single-chain kernel.*give lanes >= 2"):
        warm_up(KERNEL_GROUPS["batch"], chain, exc, model, 1e-4, lanes=1)
    rows = warm_up(KERNEL_GROUPS["batch"], chain, exc, model, 1e-4, lanes=4)
    assert [r["kernel"] for r in rows] == [BATCH_KERNEL]
    assert _dop853_kernel._group_kernel(4).signatures  # the 4-lane kernel is compiled (or loaded)


_FIRST_CALL = """
import os, sys, time
os.environ["GRANULAR_WSL_SPECIALISE_N"] = "7"
sys.path.insert(0, {tests!r})
from helpers.paper import paper_problem
from granular_wsl import integrate
chain, exc, model = paper_problem(1e-3, angles_deg=[90.0, 40.0] * 3)
cpu = time.process_time()
integrate.simulate(chain, exc, model, integrate.Solver("dop853-numba", 1e-8, 1e-8, max_rel_error=None), 1e-3)
print(time.process_time() - cpu)
"""


@functools.lru_cache(maxsize=1)
def _side_by_side_first_calls() -> list:
    """Two processes making the same first call at once, on a private copy of the package with an
    empty numba cache, started when collection ends (tests/conftest.py)."""
    import shutil
    import sys

    from wfcopy import ROOT, background, scratch

    base = scratch("granular-wsl-first-calls-")
    shutil.copytree(ROOT / "src" / "granular_wsl", base / "granular_wsl", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(base)}
    code = _FIRST_CALL.format(tests=str(ROOT / "tests"))
    runs = []
    for i in range(2):
        wd = base / f"run{i}"
        wd.mkdir()
        runs.append(background(wd, [], 600, command=[sys.executable, "-c", code], env=env,
                               label=f"first call {i + 1} of 2 (test_kernel)").start())
    return runs


start_early("side_by_side_first_calls", _side_by_side_first_calls)


@pytest.fixture
def side_by_side_first_calls():
    return _side_by_side_first_calls()


@pytest.mark.slow
def test_side_by_side_first_calls_compile_a_kernel_once(side_by_side_first_calls):
    # two processes making the same first call at once (jobs started together on a chain length no
    # warm-up compiled): one compiles, the other waits for its cache (compiled.compile_lock) and
    # loads it; each prints the CPU time of its first call
    results = [run.result() for run in side_by_side_first_calls]
    assert all(r.returncode == 0 for r in results), [r.stdout[-2000:] for r in results]
    cpu = sorted(float(r.stdout.split()[-1]) for r in results)
    assert cpu[1] > 3.0, cpu  # one compiled the 7-particle kernel (seconds of CPU)
    assert cpu[0] < 0.3 * cpu[1], cpu  # the other loaded it: a fraction of that


def test_the_other_compiled_kernels_refuse_an_unknown_kind_code():
    from granular_wsl.integrate import radau, symplectic

    chain, exc, model = paper_problem(1e-3)
    inv_delta, klin_m, sc = compiled.chain_params(chain, model)
    bad = drive.excitation_params(exc)
    bad[0] = 5.0
    n = chain.n_particles
    res = radau._radau(inv_delta, klin_m, sc, bad, 1e-4, 1e-6, 101, 1e-6, np.ones(2 * n), math.inf, 1000,
                       radau.C, radau.E, radau.T, radau.TI, radau.P, radau.MU_REAL, radau.MU_COMPLEX,
                       np.empty((101, n)), np.empty((101, n)))
    assert res[0] == compiled.BAD_EXCITATION
    status, _ = symplectic._symplectic_core(inv_delta, klin_m, sc, bad, 1e-7, 10, 11, np.ones(1),
                                            np.empty((11, n)), np.empty((11, n)))
    assert status == 2


# the pipeline's lengths and lane counts (21 particles; lanes 1 and 16, integrate.warm): where the
# pipeline has run (CI), its kernels are in numba's cache; elsewhere each is a 30-40 s compilation
@pytest.mark.parametrize("lanes", [1, pytest.param(16, marks=pytest.mark.slow)])
def test_a_kernel_specialised_for_its_length_gives_the_generic_kernels_numbers(lanes):
    # the same arithmetic with N a literal: bit for bit the generic kernel's steps and samples, on
    # a chain that is not the paper's (its angles reversed, stiffer contacts, another F0, a Hertz
    # chain pushed to open contacts; 42 state components, not a multiple of the 4-wide vectors)
    chain, exc, model = paper_problem(1e-3)
    other = chain.with_(angles_deg=chain.angles_deg[::-1], beta=chain.beta[::-1] * 1.7, precompression_N=35.0)
    strong = with_amplitude(exc, exc.amplitude_m * 40)
    excs = [exc, strong] * (lanes // 2) if lanes > 1 else [exc]
    generic = dop853.kernel(other.n_particles, lanes)
    try:
        dop853.specialise_kernels([other.n_particles])
        special = dop853.kernel(other.n_particles, lanes)
        assert special is not generic
        if lanes == 1:
            runs_ = [integrate.simulate(other, e, model, SOLVER, 1e-3) for e in (exc, strong)]
        else:
            runs_ = [integrate.simulate_batch([other] * lanes, excs, model, SOLVER, 1e-3, lanes=lanes)]
    finally:
        dop853.specialise_kernels([])
    assert dop853.kernel(other.n_particles, lanes) is generic
    if lanes == 1:
        ref = [integrate.simulate(other, e, model, SOLVER, 1e-3) for e in (exc, strong)]
        assert ref[1].extra["contacts_open_fraction"] > 0  # the strong drive opens contacts
        for a, b in zip(runs_, ref):
            assert (a.n_steps, a.n_rhs) == (b.n_steps, b.n_rhs)
            np.testing.assert_array_equal(a.u, b.u)
            np.testing.assert_array_equal(a.v, b.v)
    else:
        ref = integrate.simulate_batch([other] * lanes, excs, model, SOLVER, 1e-3, lanes=lanes)
        np.testing.assert_array_equal(runs_[0].v, ref.v)
        np.testing.assert_array_equal(runs_[0].n_steps, ref.n_steps)


def test_the_specialised_lengths_come_from_the_environment_or_fail_with_the_fix():
    assert _dop853_kernel._lengths_from("21, 42") == frozenset({21, 42})
    assert _dop853_kernel._lengths_from("all") == "all" and _dop853_kernel._lengths_from("") == frozenset()
    assert _dop853_kernel._lengths_from(None) == _dop853_kernel._lengths_from("none") == frozenset()
    for bad in ("21;42", "x", "1"):
        with pytest.raises(ValueError, match="GRANULAR_WSL_SPECIALISE_N.*fix the environment variable"):
            _dop853_kernel._lengths_from(bad)
