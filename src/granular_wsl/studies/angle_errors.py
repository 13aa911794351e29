"""Contact-angle errors of mis-set chains: one sampler, one fold.

Error model. Each contact angle is off by an independent error uniform in +-t_j (t_j the
half-width, per contact or one for all; the experiment's 2.5 deg resolution gives t = 1.25 deg):
e = t * u with unit draws u uniform in [-1, 1). The same u serve every half-width of a study
(common random numbers), which removes the sampling noise from the comparison of half-widths.

Seeding: the caller says where the unit draws come from (``uniform_errors``'s ``seeds``):

* one ``numpy.random.SeedSequence`` per chain (``chain_seeds(seed, indices)``: chain i draws
  its row from ``default_rng(SeedSequence([seed, i]))`` alone), so a chain's errors depend on
  (seed, half-width, i) only, never on how many chains are drawn with it or in which job;
* one ``SeedSequence`` for a block of chains (``SeedSequence(seed)``, the same generator as
  ``default_rng(seed)``): the rows are drawn in order from one generator, so chain i's errors
  also depend on the block's shape.

Fold. Angles are axes crossing angles in (0, 90] (``contact.check_angle``). An error pushing a
90 deg contact past 90 deg gives the crossing angle 180 - alpha: two lines crossing at 91 deg
also cross at 89 deg, so beta(90 + e) = beta(90 - e) (``fold_angle``). Errors larger than the
smallest angle would make it cross 0 (line contact) and are refused.
"""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["fold_angle", "misset_angles", "chain_seeds", "uniform_errors", "n_batches", "batch_indices"]


def fold_angle(alpha_deg: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Crossing angle in (0, 90]: alpha > 90 maps to 180 - alpha (axes are lines, not vectors)."""
    a = np.asarray(alpha_deg, dtype=float)
    a = np.where(a > 90.0, 180.0 - a, a)
    if np.any(~np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f"perturbed contact angle {a.min()!r} deg is not in (0, 90]: the angle error "
                         "exceeds the smallest contact angle; lower sweeps.angle_tolerance.half_widths_deg")
    return a


def misset_angles(angles_deg: ArrayLike, errors_deg: ArrayLike) -> NDArray[np.float64]:
    """(M, N-1) folded angles of the chains carrying ``errors_deg`` (M, N-1) (or one row)."""
    base = np.asarray(angles_deg, dtype=float)
    return fold_angle(base[None, :] + np.atleast_2d(errors_deg))


def chain_seeds(seed: int, indices: Iterable[int]) -> list[np.random.SeedSequence]:
    """One ``SeedSequence([seed, i])`` per chain index i (the per-chain convention)."""
    return [np.random.SeedSequence([int(seed), int(i)]) for i in indices]


def uniform_errors(half_width_deg: float | ArrayLike, n_contacts: int,
                   seeds: np.random.SeedSequence | Sequence[np.random.SeedSequence],
                   n_samples: int | None = None) -> NDArray[np.float64]:
    """(n_samples, n_contacts) errors t * u, u uniform in [-1, 1) (module docstring).

    ``seeds``: a list of ``SeedSequence``, one per chain (row k from ``default_rng(seeds[k])``
    alone; ``n_samples`` is its length), or one ``SeedSequence`` for the block of ``n_samples``
    rows. ``half_width_deg``: one half-width (deg) or one per contact.
    """
    hw = np.asarray(half_width_deg, dtype=float)
    if hw.ndim > 1 or (hw.ndim == 1 and hw.size != n_contacts) or not np.all(np.isfinite(hw) & (hw >= 0)):
        raise ValueError(f"angle-error half-widths must be numbers >= 0, one or one per contact ({n_contacts}), "
                         f"got {half_width_deg!r}")
    if isinstance(seeds, np.random.SeedSequence):
        if n_samples is None or n_samples < 1:
            raise ValueError(f"uniform_errors: a block seed needs n_samples >= 1, got {n_samples!r}")
        u = np.random.default_rng(seeds).uniform(-1.0, 1.0, size=(int(n_samples), int(n_contacts)))
    else:
        if n_samples is not None and n_samples != len(seeds):
            raise ValueError(f"uniform_errors: {len(seeds)} chain seeds for n_samples = {n_samples!r}")
        u = np.empty((len(seeds), int(n_contacts)))
        for k, s in enumerate(seeds):
            u[k] = np.random.default_rng(s).uniform(-1.0, 1.0, int(n_contacts))
    return u * hw


def n_batches(n_samples: int, batch_size: int) -> int:
    """ceil(n_samples / batch_size): the jobs of one half-width of a Monte Carlo over mis-set
    chains (chain i's errors depend on i alone: ``chain_seeds``); in this light module (numpy
    only), so that the workflow plans its jobs without loading the integrators."""
    if n_samples < 1 or batch_size < 1:
        raise ValueError(f"n_samples and batch_size must be >= 1, got {n_samples!r}, {batch_size!r}")
    return -(-int(n_samples) // int(batch_size))


def batch_indices(n_samples: int, batch_size: int, batch: int) -> range:
    """Global chain indices of batch ``batch`` (0-based): [batch*size, min((batch+1)*size, n))."""
    nb = n_batches(n_samples, batch_size)
    if not 0 <= batch < nb:
        raise ValueError(f"batch {batch!r} out of range: {n_samples} samples in batches of {batch_size} "
                         f"make {nb} batches (0..{nb - 1})")
    return range(batch * batch_size, min((batch + 1) * batch_size, n_samples))
