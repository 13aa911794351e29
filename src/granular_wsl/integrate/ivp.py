"""The front door: :func:`simulate` integrates Eq. (4) with (6a)/(6b) for one chain,
:func:`simulate_batch` for many, with any method of the registry (``integrate.methods``) or
``auto``. Both run the stiffness test (``integrate.stiffness``): ``auto`` routes by it, an
explicit method on a stiff problem is refused with the fix."""
from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation
from ..physics.motion import Model
from .base import Save, Simulation, Solver, saving_runner
from .dop853 import BatchResult, SavedBatch, batch_save, run_batch
from .methods import DEFAULT_METHOD, EXPLICIT_METHODS, METHODS, method
from .stiffness import GAP_REFINEMENT, choose_method


def simulate(chain: Chain, exc: Excitation, model: Model, solver: Solver, duration_s: float, *,
             refine_gaps: bool = True, allow_stiff: bool = False, save: Save | None = None,
             **options) -> Simulation:
    """Integrate Eq. (4) from rest over [0, duration_s] and sample every ``solver.dt_sample_s``.

    ``solver.method``: a name of ``integrate.METHODS`` (SciPy's ``RK45``, ``DOP853``, ``LSODA``,
    ``Radau``, ``BDF``, ``RK23`` on the Python right-hand side; the compiled ``dop853-numba``,
    ``radau-numba``; the fixed-step symplectic ``verlet``, ``yoshida4``) or ``auto``.

    * ``auto``: the compiled DOP853 unless the stiffness test finds the problem stiff, then the
      compiled Radau IIA. Where a Hertz contact opens, [.]_+ makes the right-hand side non-smooth
      and the error estimator no longer sees the local error (measured: F0 = 1e-3 N at rtol 1e-8
      gives 55 % velocity error, at 1e-10 5e-7); with ``refine_gaps`` such a DOP853 run is
      repeated at rtol / GAP_REFINEMENT and that run is returned.
    * an explicit method on a stiff problem raises SimulationError naming the fix (at its
      stability limit an explicit method rings spuriously: 10 % velocity error for
      k_wall = 1e12 N/m at rtol 1e-8); ``allow_stiff=True`` runs it anyway.
    * fixed-step methods run as asked (their step is the user's choice).

    ``Simulation.routing`` says what was chosen and why. ``save`` (``integrate.Save``): which
    particles, which of u and v, every k-th sample, the energy per particle (the compiled DOP853
    stores only that; other methods' runs are cut down afterwards). ``options`` go to the method
    (e.g. ``max_steps`` of the compiled ones). Raises SimulationError if the solver fails or a
    state is non-finite; nothing partial is returned.
    """
    if solver.method != "auto":
        spec = method(solver.method)
        if spec.kind == "symplectic":
            return replace(saving_runner(spec.name, save, chain, model)(chain, exc, model, solver, duration_s,
                                                                         **options),
                           routing="as requested (fixed step)")
        if spec.kind == "implicit" or allow_stiff:
            return replace(saving_runner(spec.name, save, chain, model)(chain, exc, model, solver, duration_s,
                                                                         **options), routing="as requested")
    name, _, reason = choose_method(chain, model, exc, solver, duration_s, strict=True)
    run_solver = replace(solver, method=name)
    run = saving_runner(name, save, chain, model)
    sim = run(chain, exc, model, run_solver, duration_s, **options)
    if solver.method == "auto":
        reason = f"auto: {reason}"
        if refine_gaps and name == DEFAULT_METHOD and model.contact == "hertz":
            frac = sim.extra["contacts_open_fraction"]  # counted by the kernel on the full grid
            if frac > 0:
                tight = replace(run_solver, rtol=solver.rtol / GAP_REFINEMENT, atol=solver.atol / GAP_REFINEMENT)
                sim = run(chain, exc, model, tight, duration_s, **options)
                reason += f"; contacts open ({frac:.1%} of contact-samples): re-run at rtol = {tight.rtol:g}"
    return replace(sim, routing=reason)


def simulate_batch(chains: Sequence[Chain], excitations: Sequence[Excitation], model: Model,
                   solver: Solver, duration_s: float, record: Sequence[int] | None = None,
                   max_steps: int = 20_000_000, lanes: int = 16,
                   out: NDArray[np.float64] | None = None, save: Save | None = None) -> BatchResult:
    """M chains (same N) in one call of the compiled DOP853 (``integrate.dop853.run_batch``:
    lock-step groups of ``lanes`` chains, threads over the groups; see there for ``record``,
    ``lanes``, ``out`` and ``save``).

    ``solver.method``: ``dop853-numba`` or ``auto``. Every chain runs the stiffness test: with
    ``auto`` a stiff chain is integrated on its own by the compiled Radau IIA and its recorded
    velocities take its row; with ``dop853-numba`` a stiff chain raises SimulationError naming
    it and the fix. Any other method: ValueError (one ``simulate`` per chain instead).
    """
    if solver.method not in ("auto", DEFAULT_METHOD):
        raise ValueError(f"simulate_batch runs {DEFAULT_METHOD!r} (or 'auto'), got solver.method = "
                         f"{solver.method!r}; for other methods call integrate.simulate per chain")
    if len(excitations) != len(chains):
        raise ValueError(f"simulate_batch needs as many excitations as chains, got {len(chains)} chains "
                         f"and {len(excitations)} excitations")
    explicit = replace(solver, method=DEFAULT_METHOD)
    routed = [choose_method(c, model, e, solver, duration_s, strict=True)[0] for c, e in zip(chains, excitations)]
    stiff = [m for m, name in enumerate(routed) if name not in EXPLICIT_METHODS]
    if not stiff:
        return run_batch(chains, excitations, model, explicit, duration_s, record, max_steps, lanes, out, save=save)
    easy = [m for m in range(len(chains)) if m not in stiff]
    n = chains[0].n_particles
    bs = batch_save(save, record, n)
    rec = bs.particle_indices(n)
    stiff_sims = [simulate(chains[m], excitations[m], model, replace(solver, method=routed[m]), duration_s,
                           max_steps=max_steps, save=bs) for m in stiff]
    t = stiff_sims[0].t
    shape = (len(chains), t.size, rec.size)
    if out is not None and not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64):
        raise ValueError(f"simulate_batch: out must be a float64 array of shape {shape} (chains, grid points, "
                         f"recorded particles), got {getattr(out, 'shape', type(out))}")
    v = np.empty(shape) if out is None else out
    u = np.empty((len(chains), t.size, stiff_sims[0].u.shape[1]))
    energy = np.empty((len(chains), t.size, n)) if bs.energy else None
    steps = np.zeros((3, len(chains)), dtype=np.int64)
    wall, threads = sum(s.wall_time_s for s in stiff_sims), 1
    if easy:
        part = run_batch([chains[m] for m in easy], [excitations[m] for m in easy], model, explicit, duration_s,
                         max_steps=max_steps, lanes=lanes, save=bs)
        v[easy] = part.v
        if isinstance(part, SavedBatch):
            u[easy] = part.u
            if energy is not None:
                energy[easy] = part.energy
        steps[:, easy] = part.n_steps, part.n_rejected, part.n_rhs
        wall, threads = wall + part.wall_time_s, part.n_threads
    for m, s in zip(stiff, stiff_sims):
        v[m] = s.v
        u[m] = s.u
        if energy is not None:
            energy[m] = s.energy
        steps[:, m] = s.n_steps, int(s.extra.get("n_rejected", 0)), s.n_rhs
    fields = dict(t=t, v=v, record=rec, n_steps=steps[0], n_rejected=steps[1], n_rhs=steps[2],
                  wall_time_s=wall, n_threads=threads)
    if u.shape[2] or energy is not None:
        return SavedBatch(**fields, u=u, energy=energy)
    return BatchResult(**fields)
