"""DOP853 for Eq. (4) with the boundary equations (6a)/(6b), compiled with numba:
``dop853-numba``, one chain (:func:`run`) or many in one call (:func:`run_batch`: groups of
L chains in lock step, ``numba.prange`` over the groups).

Layout. One kernel (``_dop853_kernel``) integrates L chains at once on lane-major vectors (index
i*L + l: state component i of chain l); L = 1 is the single-chain path. The kernel is compiled for
its lane count L and, for the lengths :func:`specialise_kernels` names, for its chain length N (a
closure over the numbers, compiled and cached by numba once per L or per (N, L); see
:func:`kernel`), so that every lane loop, and in a specialised kernel every loop, runs over a
known number of components. Everything the loops touch lives in the rows of one workspace matrix
(``_dop853_workspace``: the stages, the state, the parameters, the drive values, and the pieces of
the step: right-hand side, drive, energy, open contacts, interpolant). The stage sums, the
solution, the error estimates and the dense-output coefficients are the generated loops of
``_dop853_stages`` (``tools/dop853_codegen.py``: SciPy's tableau as literals). The drive is evaluated once
per step for all its stage times and lanes at once (``drive.drive_points``), the right-hand
side reads it from the workspace. This module is the Python side: packing the chains'
parameters, the output memory, the calls and their results.

Algorithm. Dormand-Prince 8(5,3) with Hairer's 7th-order dense output, a transcription
of SciPy's ``DOP853`` (same Butcher tableau, imported from SciPy; same error norm
``|h| e5^2 / sqrt((e5^2 + 0.01 e3^2) n)``, same step-size control SAFETY = 0.9,
factor in [0.2, 10], same initial-step selection). Given the same right-hand side the two
paths therefore take the same steps; the tests check step counts and states against SciPy's
``DOP853`` on the Python right-hand side. Tolerances follow ``Solver``: atol is relative to the
drive amplitude A on displacements and to A*omega_max on velocities. Compiled with
``fastmath={"contract"}`` (FMA fusion only): the results differ from SciPy's by that rounding,
the steps taken are still SciPy's (tested).

Output. On every grid point the kernel interpolates the state components the output needs
into a contiguous buffer, checks them finite (a non-finite sample stops the run with status
NON_FINITE) and copies them into the caller's rows: the saved particles' u and v
(``integrate.Save``: particles, variables, every k-th sample), the last particle's u (the wall
force) and, on request, the energy of every particle (:func:`particle_energy`). With a Hertz
contact law it also counts the (sample, contact) pairs with an open contact on the full grid
(``extra["contacts_open_fraction"]``). A single-chain run writes into output arrays it reuses
across calls of the same shape unless a returned ``Simulation`` still holds them
(:class:`_OutputPool`).
"""
from __future__ import annotations

import math
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, drive_max_frequency_hz
from ..physics.motion import Model, wall_force
from ._dop853_kernel import (  # noqa: F401 (this family's API)
    SPECIALISE_ENV,
    kernel,
    specialise_kernels,
    specialised_lengths,
)
from ._dop853_stages import row_width
from ._dop853_workspace import (
    N_PAR,
)
from .base import Save, Simulation, SimulationError, Solver, atol_vector, sample_grid
from .compiled import OK, P_DAMP, P_F0M, STATUS_TEXT, chain_params, compile_lock
from .drive import N_EXC, excitation_params, u0_compiled
from .stiffness import cached_velocity_scale, chain_key, memo

# ----------------------------------------------------------------------------------------------
# Python side
# ----------------------------------------------------------------------------------------------
_DEST1 = np.zeros(1, dtype=np.int64)  # one chain writes row 0
_WARM: set[Callable] = set()  # the kernels called once already (compiled or loaded)


def _chain_rows(chain: Chain, exc: Excitation, model: Model, solver: Solver) -> tuple[tuple[NDArray[np.float64], ...],
                                                                                   NDArray[np.float64], float]:
    """One chain's parameter rows R_ATOL .. R_LANE (for one lane), its excitation vector and its
    top linear eigenfrequency (rad/s), computed once per (chain, excitation, model, solver.atol)."""
    key = ("dop853 rows", chain_key(chain), exc, model, solver.atol)

    def compute():
        n = chain.n_particles
        inv_delta, klin, sc = chain_params(chain, model)
        delta = chain.delta
        scale = cached_velocity_scale(chain, exc)
        rows = (atol_vector(chain, exc, solver, scale), inv_delta, klin,
                np.full(n - 1, sc[P_F0M]), delta,
                chain.precompression_N * delta if model.contact == "hertz" else chain.k,
                np.full(n, sc[P_DAMP]), sc)
        for r in rows:
            r.flags.writeable = False
        return rows, excitation_params(exc), scale[1]
    return memo(key, compute)


def pack_parameters(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                    solver: Solver, lanes: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(par, ex, omega_max) of M = G * lanes chains: par (G, N_PAR, width) the rows R_ATOL ..
    R_LANE of each group's workspace (lane-major: index i*L + l), ex (G, L, N_EXC), and each
    chain's top linear eigenfrequency (rad/s, ``stiffness.cached_velocity_scale``)."""
    M = len(chains)
    L = lanes
    G = M // L
    n = chains[0].n_particles
    blocks = [_chain_rows(c, e, model, solver) for c, e in zip(chains, excitations)]
    par = np.zeros((G, N_PAR, row_width.py_func(n, L)))
    for r in range(N_PAR):
        a = np.array([b[0][r] for b in blocks])  # (M, k)
        k = a.shape[1]
        par[:, r, :k * L] = a.reshape(G, L, k).transpose(0, 2, 1).reshape(G, k * L) if L > 1 else a
    ex = np.array([b[1] for b in blocks]).reshape(G, L, N_EXC)
    return par, ex, np.array([b[2] for b in blocks])


class _OutputPool:
    """Output arrays of single-chain runs, reused across calls of the same shape: an array is
    handed out again only when nothing but the pool references it (``sys.getrefcount``), so a
    ``Simulation`` a caller still holds, or any view of its arrays, is never written again; the
    memory of one it dropped is reused without new page faults. Keeps at most ``max_bytes``
    (the least recently used shapes go first)."""

    def __init__(self, max_bytes: int = 64 * 2**20) -> None:
        self.max_bytes = max_bytes
        self._arrays: dict[tuple[int, ...], list[NDArray[np.float64]]] = {}
        self._lock = threading.Lock()

    def get(self, shape: tuple[int, ...]) -> NDArray[np.float64]:
        """A float64 array of ``shape`` that nothing else references (contents undefined)."""
        with self._lock:
            arrays = self._arrays.pop(shape, [])
            self._arrays[shape] = arrays  # now the most recently used
            for a in arrays:
                if sys.getrefcount(a) <= _FREE_REFS:
                    return a
            a = np.empty(shape)
            if a.nbytes <= self.max_bytes:
                arrays.append(a)
                self._evict()
            return a

    def _evict(self) -> None:
        total = sum(a.nbytes for arrays in self._arrays.values() for a in arrays)
        for shape in list(self._arrays):
            arrays = self._arrays[shape]
            while arrays and total > self.max_bytes:
                total -= arrays.pop(0).nbytes
            if not arrays:
                del self._arrays[shape]


#: references to a pooled array nobody else holds: the pool's list, the loop variable, getrefcount's argument
_FREE_REFS = 3
_POOL = _OutputPool()


def _check_out(a: NDArray[np.float64], shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == np.float64
            and a.flags.c_contiguous and a.flags.writeable):
        got = f"{type(a).__name__} {getattr(a, 'shape', '')} {getattr(a, 'dtype', '')}"
        raise ValueError(f"dop853-numba: out {name} must be a writeable C-contiguous float64 array of shape "
                         f"{shape} (samples, particles), got {got}. Fix: np.empty({shape})")
    return a


def _run_groups(n: int, L: int, par, ex, t_end: float, solver: Solver, n_t: int, every: int, max_steps: int,
                rec_u, rec_v, outs, dest, count_open: bool) -> tuple[NDArray[np.float64], float, float]:
    """The kernel on each group g (par[g], ex[g], dest[g]), in ``numba.get_num_threads()`` threads
    (the kernel releases the GIL). Returns each group's (status, n_steps, n_rejected, n_rhs,
    t_reached, n_open), the wall time and, on one thread, its CPU time (else NaN). The first call
    of a kernel in a process is preceded by a run to t = 0 with arguments of the same types:
    numba compiles or loads it then, so that the timed call is integration only."""
    k = kernel(n, L)
    args = (solver.dt_sample_s, n_t, every, solver.rtol, float(solver.max_step_s), int(max_steps), rec_u, rec_v,
            *outs)
    if k not in _WARM:  # compiled or loaded here; side by side, one process compiles (compile_lock)
        with compile_lock(k.compiled_name):
            k(par[0], ex[0], 0.0, *args, dest[0], count_open)
        _WARM.add(k)
    G = par.shape[0]
    stats = np.empty((G, 6))

    def one(g: int) -> None:
        stats[g] = k(par[g], ex[g], t_end, *args, dest[g], count_open)

    n_threads = min(int(nb.get_num_threads()), G)
    start = time.perf_counter()
    cpu = time.thread_time()
    if n_threads <= 1:
        for g in range(G):
            one(g)
        cpu = time.thread_time() - cpu
    else:
        with ThreadPoolExecutor(n_threads) as pool:
            list(pool.map(one, range(G)))
        cpu = math.nan
    return stats, time.perf_counter() - start, cpu


def run(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
        max_steps: int = 20_000_000,
        out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
        save: Save | None = None) -> Simulation:
    """``dop853-numba``: compiled DOP853 solution of Eq. (4), (6a), (6b) from
    ``physics.motion.initial_state``, sampled every ``dt_sample_s`` (called by
    ``integrate.simulate``, which checks the method and the stiffness). Raises SimulationError if
    the step size collapses, a state or a sample is non-finite or ``max_steps`` is exceeded (a
    stiff problem: ``radau-numba``, or ``auto`` to route by the stiffness test).

    ``save`` (``integrate.Save``): which particles, which of u and v, every k-th sample, and the
    energy of every particle (``Simulation.energy``), computed as the run goes; default u and v
    of every particle on every sample. ``out``: optional (u, v) arrays of the saved shape
    (samples, particles), float64, C-contiguous, that the kernel writes into and the result
    holds. Without it, the output memory of an earlier call of the same shape is reused once no
    result holds it any more (never while one does). With a Hertz contact law
    ``extra["contacts_open_fraction"]`` is the fraction of (sample, contact) pairs of the full
    grid with an open contact, x_j <= -1 (``physics.motion.contacts_open_fraction`` of u).
    """
    n = chain.n_particles
    save = Save() if save is None else save
    rec_u, rec_v = save.arrays(n)
    every = save.every
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    t_out = t_grid[::every]
    n_out = t_out.size
    par, ex, _ = pack_parameters([chain], [exc], model, solver, 1)
    if out is None:
        out_u = _POOL.get((n_out, rec_u.size))  # every row is written by the kernel when it returns OK
        out_v = _POOL.get((n_out, rec_v.size))
    else:
        out_u, out_v = (_check_out(a, (n_out, r.size), name) for a, r, name in zip(out, (rec_u, rec_v), ("u", "v")))
    out_w = _POOL.get((n_out,))  # u of the last particle: the wall force
    u0 = u0_compiled(t_out, ex[0, 0])
    out_e = np.empty((n_out, n if save.energy else 0))
    hertz = model.contact == "hertz"
    stats, wall, cpu = _run_groups(n, 1, par, ex, float(t_grid[-1]), solver, n_t, every, max_steps, rec_u, rec_v,
                              (out_u[None], out_v[None], out_w[None], out_e[None], u0[None]), _DEST1[None], hertz)
    status, n_steps, n_rej, n_rhs = (int(x) for x in stats[0, :4])
    t_reached, n_open = float(stats[0, 4]), int(stats[0, 5])
    if status != OK:
        raise SimulationError(f"{solver.method}: {STATUS_TEXT[status]} at t = {t_reached:.6g} s after {n_steps} "
                              f"steps (chain {chain.name!r}); for stiff cases use method 'radau-numba' or 'Radau' "
                              "(method 'auto' routes automatically)")
    extra: dict = {"n_rejected": int(n_rej), "kernel_cpu_s": cpu}
    if hertz:
        extra["contacts_open_fraction"] = n_open / (n_t * (n - 1))
    return Simulation(t=t_out, u=out_u, v=out_v, u0=u0, f_wall=wall_force(chain, out_w, model),
                      solver=solver.method, rtol=solver.rtol, atol=solver.atol, n_steps=int(n_steps),
                      n_rhs=int(n_rhs), wall_time_s=wall, extra=extra,
                      particles=None if save.particles is None else save.particle_indices(n),
                      energy=out_e if save.energy else None)


@dataclass
class BatchResult:
    """Velocities of M chains on the common grid t: v[m, i, k] of particle ``record[k]``.

    ``integrate.simulate_batch`` fills the per-chain record (``run_batch`` leaves it empty): the
    method, rtol, atol and routing of the run that produced each row, its error estimate (as
    ``Simulation.error_estimate``) and how it was made, refinements and open-contact fraction;
    its ``wall_time_s`` is that of every batch the call integrated (runs, refinements, companions)."""

    t: NDArray[np.float64]
    v: NDArray[np.float64]  # (M, n_t, n_record) m/s
    record: NDArray[np.int64]
    n_steps: NDArray[np.int64]
    n_rejected: NDArray[np.int64]
    n_rhs: NDArray[np.int64]
    wall_time_s: float
    n_threads: int
    method: tuple[str, ...] = ()
    rtol: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    atol: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    routing: tuple[str, ...] = ()
    error_estimate: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))
    error_method: tuple[str, ...] = ()
    max_rel_error: float | None = None
    n_refinements: NDArray[np.int64] = field(default_factory=lambda: np.empty(0, dtype=np.int64))
    open_contact_fraction: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))


@dataclass
class SavedBatch(BatchResult):
    """A ``BatchResult`` with what ``Save`` asked for beyond the velocities: u[m, i, k] of particle
    ``record[k]`` (m; no columns unless "u" was asked for) and the energy of every particle
    energy[m, i, j] (J; None unless ``Save(energy=True)``). ``v`` has no columns unless "v" was
    asked for."""

    u: NDArray[np.float64] = field(default_factory=lambda: np.empty((0, 0, 0)))
    energy: NDArray[np.float64] | None = None


def run_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
              solver: Solver, duration_s: float, *, record: Sequence[int] | None = None,
              max_steps: int = 20_000_000, lanes: int = 16,
              out: NDArray[np.float64] | None = None, save: Save | None = None) -> BatchResult:
    """Advance M chains (same N; any angles, F0, drive amplitudes or frequencies) in one call.

    ``lanes = 1``: every chain keeps its own adaptive step (results equal the single-chain
    path's bit for bit). ``lanes = L > 1`` (default 16): groups of L chains advance in lock step
    with one step size, accepted only when *each* chain's own SciPy error norm is below one,
    so every chain meets the tolerance; the loops then run over the L chains and vectorise
    (SIMD). Groups (or chains) are spread over ``numba.get_num_threads()`` threads.
    ``record`` picks the particles (0-based) whose velocities are stored (default all).
    ``out``: optional C-contiguous float64 array of shape (M, n_t, len(record)) to write the
    velocities into (a sweep running many batches reuses one buffer instead of faulting in
    fresh memory for every batch); ``BatchResult.v`` is then ``out``.
    ``save`` (``integrate.Save``, instead of ``record``): the particles, which of u and v, every
    k-th sample, the energy of every particle; with u or the energy asked for the result is a
    :class:`SavedBatch`. Raises SimulationError naming the first chain (or group) that failed.
    """
    if solver.method != "dop853-numba":
        raise ValueError(f"simulate_batch runs the compiled DOP853 only: solver.method must be 'dop853-numba', "
                         f"got {solver.method!r} (stiff chains: integrate.simulate per chain with 'radau-numba', or solver.method 'auto')")
    M = len(chains)
    if M == 0 or len(excitations) != M:
        raise ValueError(f"simulate_batch needs as many excitations as chains (>0), got {M} chains "
                         f"and {len(excitations)} excitations")
    n = chains[0].n_particles
    for c in chains:
        if c.n_particles != n:
            raise ValueError(f"simulate_batch: chain {c.name!r} has {c.n_particles} particles, the first "
                             f"has {n}; batch chains of equal length")
    if not (isinstance(lanes, int) and lanes >= 1):
        raise ValueError(f"simulate_batch: lanes must be a positive integer, got {lanes!r}")
    save = batch_save(save, record, n)
    rec_u, rec_v = save.arrays(n)
    rec = save.particle_indices(n)
    every = save.every
    n_t, t_grid = sample_grid(duration_s, solver.dt_sample_s)
    t_out = t_grid[::every]
    n_out = t_out.size
    L = lanes
    G = -(-M // L)
    # Lock-step groups take the smallest step of their chains, so group chains that need
    # similar steps: sorted by the drive's top frequency, then by the chain's top eigenfrequency
    # (10-30 % fewer steps than arbitrary groups in a frequency sweep; no effect when L = 1).
    omega_max = np.array([cached_velocity_scale(c, e)[1] for c, e in zip(chains, excitations)])
    order = np.lexsort((omega_max, [drive_max_frequency_hz(e) for e in excitations])) if L > 1 else np.arange(M)
    # pad the last group with copies of its last chain; a copy computes the same numbers bit
    # for bit in the same thread, so it may write the same output row
    slots = np.r_[order, np.full(G * L - M, order[-1])]
    dest = slots.reshape(G, L)
    par, ex, _ = pack_parameters([chains[m] for m in slots], [excitations[m] for m in slots], model, solver, L)
    shape = (M, n_out, rec_v.size)
    if out is None:
        out = np.empty(shape)
    elif not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
              and out.flags.c_contiguous and out.flags.writeable):
        raise ValueError(f"simulate_batch: out must be a writeable C-contiguous float64 array of shape {shape} "
                         f"(chains, grid points, recorded particles), got "
                         f"{getattr(out, 'shape', type(out))} {getattr(out, 'dtype', '')}")
    out_u = np.empty((M, n_out, rec_u.size))
    out_e = np.empty((M, n_out, n if save.energy else 0))
    u0 = np.array([u0_compiled(t_out, excitation_params(e)) for e in excitations]) if save.energy else np.empty((1, 0))
    gstats, wall, _ = _run_groups(n, L, par, ex, float(t_grid[-1]), solver, n_t, every, max_steps, rec_u, rec_v,
                               (out_u, out, np.empty((1, 0)), out_e, u0), dest, False)
    group_of = np.empty(M, dtype=np.int64)
    group_of[order] = np.arange(M) // L
    stats = gstats[group_of]  # a chain reports its group's steps (its own when L = 1)
    bad = np.flatnonzero(stats[:, 0] != OK)
    if bad.size:
        m = int(bad[0])
        raise SimulationError(f"batch chain {m} ({chains[m].name!r}): {STATUS_TEXT[int(stats[m, 0])]} at "
                              f"t = {stats[m, 4]:.6g} s")
    fields = dict(t=t_out, v=out, record=rec, n_steps=stats[:, 1].astype(np.int64),
                  n_rejected=stats[:, 2].astype(np.int64), n_rhs=stats[:, 3].astype(np.int64),
                  wall_time_s=wall, n_threads=int(nb.get_num_threads()))
    if rec_u.size or save.energy:
        return SavedBatch(**fields, u=out_u, energy=out_e if save.energy else None)
    return BatchResult(**fields)


def batch_save(save: Save | None, record: Sequence[int] | None, n_particles: int) -> Save:
    """The ``Save`` of a batch: ``save``, or the velocities of ``record`` (all particles if None);
    ValueError if both are given or ``record`` is not a list of particles."""
    if save is not None:
        if record is not None:
            raise ValueError("simulate_batch: give either record= or save=, not both (save=Save(particles=...) "
                             "names the particles)")
        save.particle_indices(n_particles)
        return save
    if record is None:
        return Save(variables=("v",))
    rec = np.asarray(record)
    if rec.ndim != 1 or rec.size == 0 or not np.issubdtype(rec.dtype, np.integer) or rec.min() < 0 \
            or rec.max() >= n_particles:
        raise ValueError(f"record must list particle indices in [0, {n_particles - 1}], got {record!r}")
    return Save(particles=tuple(int(i) for i in rec), variables=("v",))
