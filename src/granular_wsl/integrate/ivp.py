"""The front door: :func:`simulate` integrates Eq. (4) with (6a)/(6b) for one chain,
:func:`simulate_batch` for many, with any method of the registry (``integrate.methods``) or
``auto``. Both run the stiffness test (``integrate.stiffness``): ``auto`` routes by it, an
explicit method on a stiff problem is refused with the fix. Both estimate the error of every
run and meet ``Solver.max_rel_error`` by the policy of ``integrate.accuracy``; ``save=``
(``integrate.Save``) keeps only some particles, variables or samples of the run accepted."""
from __future__ import annotations

import functools
import inspect
import math
from dataclasses import replace
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Chirp, Excitation
from ..physics.motion import Model
from .accuracy import Outcome, Run, Runner, meet_target, open_contact_fraction, screen_open_contacts
from .base import Save, Simulation, SimulationError, Solver, apply_save, check_record, sample_grid
from .dop853 import BatchResult, SavedBatch, batch_save, run_batch
from .methods import DEFAULT_METHOD, EXPLICIT_METHODS, METHODS, method
from .stiffness import choose_method



@functools.cache
def takes_save(name: str) -> bool:
    """Whether the ``run`` of method ``name`` stores only what ``save=`` asks for (the compiled DOP853)."""
    return "save" in inspect.signature(METHODS[name].runner()).parameters


def saving_runner(name: str, save: Save | None, chain: Chain, model: Model) -> Callable[..., Simulation]:
    """The ``run`` of method ``name`` (``integrate.METHODS``) keeping what ``save`` asks for: the
    method itself when it takes ``save=`` (the compiled DOP853 stores only that), else its full
    run cut down by :func:`apply_save`."""
    run = METHODS[name].runner()
    if save is None:
        return run
    if takes_save(name):
        return functools.partial(run, save=save)

    def run_and_cut(*args: Any, **kwargs: Any) -> Simulation:
        return apply_save(run(*args, **kwargs), save, chain, model)
    return run_and_cut


def route(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float,
          allow_stiff: bool = False) -> tuple[str, str]:
    """(method, reason): the method that integrates this problem and why (the stiffness test for
    ``auto`` and for explicit methods, which are refused on a stiff problem unless ``allow_stiff``)."""
    if solver.method != "auto":
        spec = method(solver.method)
        if spec.kind == "symplectic":
            return solver.method, "as requested (fixed step)"
        if spec.kind == "implicit" or allow_stiff:
            return solver.method, "as requested"
    name, _, reason = choose_method(chain, model, exc, solver, duration_s, strict=True)
    return name, f"auto: {reason}" if solver.method == "auto" else reason


def simulate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float, *,
             refine_gaps: bool = True, allow_stiff: bool = False, save: Save | None = None,
             **options) -> Simulation:
    """Integrate Eq. (4) from ``physics.motion.initial_state`` (rest, or an impact's velocity of
    particle 1) over [0, duration_s] and sample every ``solver.dt_sample_s``.

    ``solver.method``: a name of ``integrate.METHODS`` (SciPy's ``RK45``, ``DOP853``, ``LSODA``,
    ``Radau``, ``BDF``, ``RK23`` on the Python right-hand side; the compiled ``dop853-numba``
    (the default), ``radau-numba``; the fixed-step symplectic ``verlet``, ``yoshida4``) or ``auto``.

    * ``auto``: the compiled DOP853 unless the stiffness test finds the problem stiff, then the
      compiled Radau IIA.
    * an explicit method on a stiff problem raises SimulationError naming the fix (at its
      stability limit an explicit method rings spuriously: 10 % velocity error for
      k_wall = 1e12 N/m at rtol 1e-8); ``allow_stiff=True`` runs it anyway.

    Accuracy (``integrate.accuracy``; docs/numerics.md). Every run estimates its velocity error
    max|v - v_exact| / max|v| by a companion run (adaptive methods: the problem at rtol/10 and
    atol/10; fixed-step methods: Richardson with step 2h) and must meet ``solver.max_rel_error``
    (default 1e-6):

    * adaptive methods (every method but ``verlet``/``yoshida4``): where a contact opens (a
      Hertz contact or an end spring; [.]_+ makes the right-hand side non-smooth and the step
      control blind: F0 = 1e-3 N gives 55 % velocity error at rtol 1e-8) the run is repeated at
      rtol/100 and atol/100 (``refine_gaps=False``: not); then, while the estimate exceeds the
      target, at rtol and atol tightened by 10-1000x (at most 3 times, not below rtol 1e-12).
      The refined run is returned; ``routing`` and ``refinement`` say what was re-run and why.
      A run that cannot meet the target raises SimulationError naming the fix.
    * fixed-step methods: a run over its target raises SimulationError with the step that
      would meet it (the step is the caller's choice).
    * ``max_rel_error = math.inf``: no target (estimated and recorded; the re-run where contacts
      open still happens); ``None``: no estimate, the run as asked.

    The result records ``error_estimate``, ``error_method``, ``max_rel_error``, ``refinement``,
    ``open_contact_fraction`` and the requested tolerances (``Simulation.accuracy()``).

    ``save`` (``integrate.Save``): which particles, which of u and v, every k-th sample, the
    energy per particle. The estimate stays that of the whole trajectory: every run of the policy
    (the first, any refinement, every companion) stores the velocities of *every* particle on
    *every* sample (and every particle's u where a Hertz contact may open, for the open-contact
    fraction), and ``save`` cuts the accepted run down at the end, so ``error_estimate``,
    ``refinement`` and the kept values are those of the same call without ``save``, bit for bit
    (the compiled DOP853 stores no more than that: no u of a linear chain, the energy computed as
    it runs; companions store velocities only). With ``max_rel_error = None`` nothing is
    compared, the compiled DOP853 stores only what ``save`` asks for, and the open-contact
    fraction is NaN unless u of every particle is kept.
    ``options`` go to the method (e.g. ``max_steps`` of the compiled ones; ``out`` of the
    compiled DOP853, arrays of the saved shape). Raises ValueError
    for a drive above the sampling Nyquist frequency or a pulse longer than the record
    (``base.check_record``), SimulationError if the solver fails or a state is non-finite;
    nothing partial is returned.
    """
    check_record(exc, solver.dt_sample_s, duration_s)
    name, reason = route(chain, exc, model, solver, duration_s, allow_stiff)
    run_solver = replace(solver, method=name)
    if save is not None:
        save.particle_indices(chain.n_particles)  # ValueError before any run
    stored = _policy_save(save, model, estimated=solver.max_rel_error is not None)
    result = meet_target(_single_runner(chain, exc, model, stored, save, **options), run_solver, duration_s,
                         refine_gaps, chirp=isinstance(exc, Chirp))
    sim = result.run.result
    if save is not None and not _stores(name, stored, save):  # the accepted run, cut to what save asks for
        sim = apply_save(sim, save, chain, model)
    out = options.get("out")
    if out is not None and sim.u is not out[0]:  # a refined or cut run: into the caller's buffers
        for a, b, what in zip(out, (sim.u, sim.v), ("u", "v")):
            if not (isinstance(a, np.ndarray) and a.shape == b.shape and a.dtype == np.float64):
                raise ValueError(f"simulate: out {what} must be a float64 array of shape {b.shape} (samples, "
                                 f"saved particles), got {getattr(a, 'shape', type(a))}. Fix: np.empty({b.shape})")
        np.copyto(out[0], sim.u)
        np.copyto(out[1], sim.v)
        sim = replace(sim, u=out[0], v=out[1])
    refinement = "; ".join(result.steps)
    return replace(sim, routing=f"{reason}; {refinement}" if refinement else reason,
                   error_estimate=result.estimate, error_method=result.how, max_rel_error=solver.max_rel_error,
                   refinement=refinement, n_refinements=len(result.steps),
                   open_contact_fraction=result.run.open_fraction, rtol_requested=solver.rtol,
                   atol_requested=solver.atol)


#: what a DOP853 companion stores: the velocities of every particle on every sample, all the estimate compares
COMPANION_SAVE = Save(variables=("v",))


def _policy_save(save: Save | None, model: Model, estimated: bool) -> Save | None:
    """What the policy's runs (not companions) store for a caller's ``save``: ``save`` itself
    without an estimate; with one, every particle's velocities on every sample (the estimate
    compares them), every particle's u where a Hertz contact may open (the open-contact fraction)
    or where u is asked for, and the energy where asked (None: everything, the default)."""
    if save is None or not estimated:
        return save
    u = model.contact == "hertz" or "u" in save.variables
    return Save(variables=("u", "v") if u else ("v",), energy=save.energy)


def _stores(name: str, stored: Save | None, save: Save | None) -> bool:
    """Whether a run of method ``name`` asked to store ``stored`` holds exactly what ``save`` asks for."""
    return stored == save and (save is None or takes_save(name))


def _single_runner(chain: Chain, exc: Excitation, model: Model, stored: Save | None, save: Save | None,
                   out: Any = None, **options: Any) -> Runner:
    """``accuracy.meet_target``'s runner for one chain: one call of the method (``options`` also
    to compiled companions), each run storing ``stored`` (:func:`_policy_save`; a method without
    ``save=`` stores everything), each DOP853 companion the velocities only. Only the first run
    writes into ``out``, and only if it stores what ``save`` asks for: a companion or a refined run
    must not overwrite the run it is compared with. (A DOP853 companion by the batch kernel, which
    interpolates velocities only, costs less CPU on one numba thread, 0.6-0.9x against 1.1-1.2x
    of a run, but more on two, 1.4x: its parallel launch; measured on the paper's scenes.)"""
    first = [] if out is None else [out]
    n = chain.n_particles

    def run(solver: Solver, duration_s: float, companion: bool) -> Run:
        spec = METHODS[solver.method]
        opts = dict(options if spec.compiled or not companion else {})
        keep = COMPANION_SAVE if companion else stored
        if not companion and first and _stores(solver.method, stored, save):
            opts["out"] = first.pop()
        runner = saving_runner(solver.method, keep if takes_save(solver.method) else None, chain, model)
        sim = runner(chain, exc, model, solver, duration_s, **opts)
        if companion:
            return Run(sim.v, math.nan, sim)
        whole_u = sim.particles is None and sim.u.shape[1] == n
        frac = open_contact_fraction(chain, model, sim.u, sim.u0) if whole_u or model.contact != "hertz" else math.nan
        return Run(sim.v, frac, sim)
    return run


def simulate_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                   solver: Solver, duration_s: float, *, record: Sequence[int] | None = None,
                   max_steps: int = 20_000_000, lanes: int = 16,
                   out: NDArray[np.float64] | None = None, save: Save | None = None) -> BatchResult:
    """M chains (same N) in one call of the compiled DOP853 (``integrate.dop853.run_batch``:
    lock-step groups of ``lanes`` chains, threads over the groups; see there for ``record``,
    ``lanes``, ``out`` and ``save``).

    ``solver.method``: ``dop853-numba`` or ``auto``. Every chain runs the stiffness test: with
    ``auto`` a stiff chain is integrated on its own by :func:`simulate` (the compiled Radau IIA)
    and its recorded velocities take its row; with ``dop853-numba`` a stiff chain raises
    SimulationError naming it and the fix. Any other method: ValueError (one ``simulate`` per
    chain instead).

    Accuracy: every chain goes through the policy of :func:`simulate` (``accuracy.meet_target``),
    its runs and companions integrated in batches (one batch per tolerance the chains need), so
    every chain gets the answer ``simulate`` gives it (with ``lanes = 1`` bit for bit).
    Contacts are screened on the velocities (displacements by the trapezoidal rule, with a
    margin of twice its error bound); a chain in which one may have opened is integrated by
    :func:`simulate` itself. The error is estimated on every particle and every sample: with a
    ``record`` subset or a ``save`` (``integrate.Save``: particles, u and/or v, every k-th sample,
    energy per particle; the result is then a ``SavedBatch`` if u or the energy is kept) the
    policy's runs still store every particle's velocities on every sample (held during the call),
    and each chain's accepted run is cut down to what was asked, so every estimate, refinement
    and kept value is that of the call without ``record``/``save``, bit for bit. With
    ``max_rel_error = None`` the batch stores only what was asked. ``BatchResult`` records per
    chain the method, rtol, atol, routing, error estimate and refinements.
    """
    if solver.method not in ("auto", DEFAULT_METHOD):
        raise ValueError(f"simulate_batch runs {DEFAULT_METHOD!r} (or 'auto'), got solver.method = "
                         f"{solver.method!r}; for other methods call integrate.simulate per chain")
    if len(excitations) != len(chains):
        raise ValueError(f"simulate_batch needs as many excitations as chains, got {len(chains)} chains "
                         f"and {len(excitations)} excitations")
    n = chains[0].n_particles
    asked = batch_save(save, record, n)  # what to keep (ValueError for a bad record or save)
    for e in excitations:
        check_record(e, solver.dt_sample_s, duration_s)
    explicit = replace(solver, method=DEFAULT_METHOD)
    routes = [route(c, e, model, solver, duration_s) for c, e in zip(chains, excitations)]
    alone = [m for m, (name, _) in enumerate(routes) if name not in EXPLICIT_METHODS]  # stiff: simulate each
    easy = [m for m in range(len(chains)) if m not in alone]
    rec_u, rec_v = asked.arrays(n)
    rec, every = asked.particle_indices(n), asked.every
    # what the policy's runs store: every particle's v on every sample (+ u, energy if asked), cut at the end
    stored = asked if solver.max_rel_error is None else Save(
        variables=("u", "v") if rec_u.size else ("v",), energy=asked.energy)
    cut = stored != asked
    direct = out is not None and not cut and not alone  # the asked runs write straight into out
    outcomes, runs = _batch_policy(easy, chains, excitations, model, explicit, duration_s, stored,
                                   max_steps, lanes, out if direct else None)
    alone = sorted(alone + [m for m in easy if m not in outcomes])  # handed over: a contact may have opened
    sims = {m: simulate(chains[m], excitations[m], model, solver, duration_s, max_steps=max_steps, save=asked)
            for m in alone}
    t = sample_grid(duration_s, solver.dt_sample_s)[1][::every]
    shape = (len(chains), t.size, rec_v.size)
    if out is not None and not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64):
        raise ValueError(f"simulate_batch: out must be a float64 array of shape {shape} (chains, grid points, "
                         f"recorded particles), got {getattr(out, 'shape', type(out))}")
    first = runs[0] if runs else None
    # every chain accepted its run of the first batch, which holds what was asked in the chains' order: its arrays
    whole = (out is None and not cut and len(outcomes) == len(chains)
             and all(o.run.result[0] is first for o in outcomes.values()))
    v = first.v if whole else np.empty(shape) if out is None else out
    u = first.u if whole and rec_u.size else np.empty((len(chains), t.size, rec_u.size))
    energy = (first.energy if whole else np.empty((len(chains), t.size, n))) if asked.energy else None
    steps = np.zeros((3, len(chains)), dtype=np.int64)
    rows = {}
    for m, o in outcomes.items():
        res, j = o.run.result
        if not (res.v is v and j == m):
            v[m] = res.v[j][::every][:, rec_v] if cut else res.v[j]
        if rec_u.size and not (res.u is u and j == m):
            u[m] = res.u[j][::every][:, rec_u] if cut else res.u[j]
        if energy is not None and not (res.energy is energy and j == m):
            energy[m] = res.energy[j][::every] if cut else res.energy[j]
        steps[:, m] = res.n_steps[j], res.n_rejected[j], res.n_rhs[j]
        rows[m] = (DEFAULT_METHOD, o.solver.rtol, o.solver.atol, "; ".join((routes[m][1], *o.steps)), o.estimate,
                   o.how, len(o.steps), 0.0 if solver.max_rel_error is not None else math.nan)
    for m, s in sims.items():
        v[m] = s.v
        u[m] = s.u
        if energy is not None:
            energy[m] = s.energy
        steps[:, m] = s.n_steps, int(s.extra.get("n_rejected", 0)), s.n_rhs
        rows[m] = (s.solver, s.rtol, s.atol, s.routing, s.error_estimate, s.error_method, s.n_refinements,
                   s.open_contact_fraction)
    cols = list(zip(*(rows[m] for m in range(len(chains)))))
    fields = dict(t=t, v=v, record=rec, n_steps=steps[0], n_rejected=steps[1], n_rhs=steps[2],
                  wall_time_s=sum(r.wall_time_s for r in runs) + sum(s.wall_time_s for s in sims.values()),
                  n_threads=runs[0].n_threads if runs else 1, method=cols[0], rtol=np.array(cols[1], float),
                  atol=np.array(cols[2], float), routing=cols[3], error_estimate=np.array(cols[4], float),
                  error_method=cols[5], max_rel_error=solver.max_rel_error,
                  n_refinements=np.array(cols[6], np.int64), open_contact_fraction=np.array(cols[7], float))
    if rec_u.size or energy is not None:
        return SavedBatch(**fields, u=u, energy=energy)
    return BatchResult(**fields)


class _Missing(Exception):
    """A run the policy asks for that no batch has integrated yet (its key)."""


class _HandOver(Exception):
    """A contact may have opened in this chain's run: ``simulate`` takes the chain."""


def _batch_policy(easy: list[int], chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                  solver: Solver, duration_s: float, stored: Save, max_steps: int, lanes: int,
                  out: NDArray[np.float64] | None) -> tuple[dict[int, Outcome], list[BatchResult]]:
    """``accuracy.meet_target`` for the chains ``easy``, every run it asks for integrated by
    ``run_batch``: the policy of each pending chain is replayed from its start against the runs
    integrated so far until it asks for one that is missing; the missing runs (grouped by solver
    and duration) are integrated in one batch each, and so on until every policy has finished.
    The runs store ``stored``, the companions every particle's velocities (``COMPANION_SAVE``).
    Returns the outcomes (without the chains handed over to ``simulate``) and the batches run."""
    memo: dict[tuple[int, tuple], Run] = {}
    screen = solver.max_rel_error is not None  # the policy needs to know about open contacts

    def runner(m: int):
        def run(s: Solver, duration: float, companion: bool) -> Run:
            key = (s.method, s.rtol, s.atol, s.dt_sample_s, duration, companion)
            if (m, key) not in memo:
                raise _Missing(key)
            got = memo[m, key]
            if not companion and math.isnan(got.open_fraction):
                raise _HandOver
            return got
        return run

    base = (solver.method, solver.rtol, solver.atol, solver.dt_sample_s, duration_s, False)
    need: dict[tuple, list[int]] = {base: list(easy)} if easy else {}
    batches: list[BatchResult] = []
    outcomes: dict[int, Outcome] = {}
    pending = list(easy)
    while need:
        for key, ms in need.items():
            method, rtol, atol, dt, duration, companion = key
            s = replace(solver, rtol=rtol, atol=atol, dt_sample_s=dt)
            res = run_batch([chains[m] for m in ms], [excitations[m] for m in ms], model, s, duration,
                            max_steps=max_steps, lanes=lanes, out=out if key == base else None,
                            save=COMPANION_SAVE if companion else stored)
            batches.append(res)
            for j, m in enumerate(ms):
                suspect = screen and not companion and screen_open_contacts(chains[m], excitations[m], model, res.t,
                                                                            res.v[j])
                memo[m, key] = Run(res.v[j], math.nan if companion or suspect else 0.0, (res, j))
        need = {}
        for m in list(pending):
            try:
                outcomes[m] = meet_target(runner(m), solver, duration_s)
            except SimulationError as err:
                raise SimulationError(f"batch chain {m} ({chains[m].name!r}): {err}") from err
            except _Missing as miss:
                need.setdefault(miss.args[0], []).append(m)
                continue
            except _HandOver:
                pass
            pending.remove(m)
    return outcomes, batches
