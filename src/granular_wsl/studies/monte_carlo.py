"""The angle-tolerance Monte Carlo in batches: one batch of chains per job, any batch size.

Error model of ``angle_errors`` (errors uniform in +-half_width, independent per contact,
folded into (0, 90]). A study is (seed, half-width, n_samples); its chains are numbered
0 .. n_samples-1 and cut into ``n_batches(n_samples, batch_size)`` batches of consecutive indices.

Seeding. Chain i draws its standard errors u_i (uniform in [-1, 1), one per contact) from its
own generator, ``numpy.random.default_rng(SeedSequence([seed, i]))``
(``angle_errors.chain_seeds``), and its angle errors are half_width * u_i. So a chain's errors
depend on (seed, half-width, i) only, never on the batch size or on which job draws it, and a
merged table does not depend on how the study was cut.
The same u_i serve every half-width (common random numbers): the half-widths are compared on
the same realisations, which removes the sampling noise from their differences.

Nonlinear check. Chains with i % nonlinear_every == 0 (0: none) are also run through the
nonlinear model (Eq. 4): one GMSP per WSL at the chain's own linear WSL frequency, all of a
batch's runs in one ``integrate.simulate_batch`` call. With ``lanes=1`` (the default) every run
keeps its own adaptive step and its result does not depend on the other runs of its batch; with
lanes = L > 1 groups of L runs advance in lock step with one step size (each run still meets the
tolerance), 0.8-3.3x less CPU depending on the load (benchmarks/mc_throughput.py), but a run's result then changes with its
group, i.e. with batch_size, at the level of the tolerance. The ring-down peak (``sweeps.ringdown_frequency``)
gives the nonlinear WSL frequency, compared with the linear one per chain (``nl_minus_linear_hz``).
Memory of the call: runs x n_t x N x 8 B (n_t samples of the record at the solver's dt_sample_s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from ..analysis.mc_stats import (
    excess_kurtosis,
    mean_ci,
    n_for_std_precision,
    std_ci_chi2,
    std_ci_kurtosis,
)
from ..analysis.wsl import WSLCriteria, localisation
from ..analysis.wsl_tracking import WSLReference, track_wsl, wsl_reference
from ..integrate.base import Solver
from ..integrate.ivp import simulate_batch
from ..physics.chain import Chain, ChainFactory
from ..physics.excitation import GaussianPulse
from ..physics.linear import Eigenmodes, eigenmodes
from ..physics.motion import Model
from .angle_errors import batch_indices, chain_seeds, misset_angles, n_batches, uniform_errors
from .sweeps import ringdown_frequency, summarise_angle_tolerance

__all__ = ["n_batches", "batch_indices", "nonlinear_indices", "angle_tolerance_linear", "mc_batch",
           "summarise_monte_carlo", "CI_LEVEL"]

#: confidence level of every interval in the summary table
CI_LEVEL = 0.95


def nonlinear_indices(indices: Sequence[int], nonlinear_every: int) -> list[int]:
    """The indices (of ``indices``) with i % nonlinear_every == 0; none for nonlinear_every = 0."""
    if nonlinear_every < 0:
        raise ValueError(f"nonlinear_every must be >= 0, got {nonlinear_every!r}")
    return [] if nonlinear_every == 0 else [i for i in indices if i % nonlinear_every == 0]


def _wsl_rows(modes: Eigenmodes, ref: WSLReference) -> list[dict[str, float]]:
    idx, mac = track_wsl(modes, ref)
    rows = []
    for w, (i, q) in enumerate(zip(idx, mac)):
        p = modes.shapes[:, i] ** 2
        _, pn, centre = localisation(p, 0.5)
        on = [j - 1 for j in ref.peak_particles[w]]
        rows.append({"wsl": ref.labels[w], "freq_hz": float(modes.freq_hz[i]), "mode_index": int(i),
                     "mac": float(q), "pair_energy_fraction": float(p[on].sum() / p.sum()),
                     "participation": pn, "centre_particle": centre})
    return rows


def angle_tolerance_linear(angles_deg: Sequence[float], factory: ChainFactory, half_width_deg: float, seed: int,
                           indices: Sequence[int], criteria: WSLCriteria = WSLCriteria()
                           ) -> tuple[pd.DataFrame, dict[int, Chain], WSLReference]:
    """(table, {i: chain}, nominal WSLs) of the linear WSLs of mis-set chains ``indices``.

    Table: one row per (chain, WSL), columns half_width_deg, seed, sample (the global index i),
    wsl, method ('linear'), freq_hz, freq_nominal_hz, rel_shift (f/f_nominal - 1), mode_index,
    mac, pair_energy_fraction (energy on the nominal peak particles), participation,
    centre_particle, key_contact (the contact between the first two peak particles: 2 for
    WSL1 = {2, 3}) and key_angle_error_deg (its error).
    """
    if not (math.isfinite(half_width_deg) and half_width_deg >= 0):
        raise ValueError(f"sweeps.angle_tolerance.*.half_widths_deg must hold numbers >= 0, got {half_width_deg!r}")
    base = np.asarray(angles_deg, dtype=float)
    nominal = factory.chain(base, "nominal")
    ref = wsl_reference(nominal, criteria)
    err = uniform_errors(half_width_deg, base.size, chain_seeds(seed, indices))
    angles = misset_angles(base, err)
    rows, chains = [], {}
    for k, i in enumerate(indices):
        chain = factory.chain(angles[k], f"sample{i}")
        chains[int(i)] = chain
        for w, r in enumerate(_wsl_rows(eigenmodes(chain), ref)):
            key = ref.peak_particles[w][0]  # contact j joins particles j and j+1
            rows.append({"half_width_deg": float(half_width_deg), "seed": int(seed), "sample": int(i),
                         "method": "linear", **r, "freq_nominal_hz": float(ref.freq_hz[w]),
                         "rel_shift": r["freq_hz"] / float(ref.freq_hz[w]) - 1.0,
                         "key_contact": key, "key_angle_error_deg": float(err[k, key - 1])})
    return pd.DataFrame(rows), chains, ref


@dataclass(frozen=True)
class NonlinearRuns:
    """The nonlinear model's runs of a Monte Carlo batch: every ``every``-th chain (0: none), each
    driven at each of its linear WSL frequencies by a Gaussian-modulated sine pulse of
    ``amplitude_m`` and ``fwhm_s``, integrated by ``solver`` (``lanes`` chains in lock step) over
    the pulse and ``ringdown_s`` of ring-down, whose peak gives the nonlinear WSL frequency."""

    every: int
    amplitude_m: float
    model: Model
    solver: Solver
    fwhm_s: float
    ringdown_s: float
    lanes: int = 1


def mc_batch(angles_deg: Sequence[float], factory: ChainFactory, half_width_deg: float, seed: int,
             indices: Sequence[int], nonlinear: NonlinearRuns | None = None,
             criteria: WSLCriteria = WSLCriteria()) -> pd.DataFrame:
    """Tidy table of one batch, one row per (chain, WSL, method).

    Linear rows are those of ``angle_tolerance_linear``. Nonlinear rows add freq_linear_hz (the
    chain's linear WSL frequency), nl_minus_linear_hz, amplitude_m, integrator and resolution_hz
    (1 / ringdown_s).
    """
    lin, chains, ref = angle_tolerance_linear(angles_deg, factory, half_width_deg, seed, indices, criteria)
    if nonlinear is None:
        return lin
    nr = nonlinear
    nl = set(nonlinear_indices(indices, nr.every))
    runs = lin[lin["sample"].isin(sorted(nl))]
    if runs.empty:
        return lin
    amplitude_m, solver, ringdown_s, lanes = nr.amplitude_m, nr.solver, nr.ringdown_s, nr.lanes
    excs = [GaussianPulse(float(amplitude_m), float(f), nr.fwhm_s) for f in runs["freq_hz"]]
    res = simulate_batch([chains[int(i)] for i in runs["sample"]], excs, nr.model, solver,
                         max(e.end_s for e in excs) + ringdown_s, lanes=lanes)
    out = []
    for m, (_, r) in enumerate(runs.iterrows()):
        f, frac, pn = ringdown_frequency(res.t, res.v[m], excs[m].end_s, r["freq_hz"],
                                         ref.peak_particles[ref.index(r["wsl"])])
        out.append({**r.to_dict(), "method": "nonlinear", "freq_linear_hz": r["freq_hz"], "freq_hz": f,
                    "nl_minus_linear_hz": f - r["freq_hz"], "rel_shift": f / r["freq_nominal_hz"] - 1.0,
                    "pair_energy_fraction": frac, "participation": pn, "amplitude_m": float(amplitude_m),
                    "integrator": f"simulate_batch({solver.method}, lanes={lanes})", "resolution_hz": 1.0 / ringdown_s})
    return pd.concat([lin, pd.DataFrame(out)], ignore_index=True)


def _interval_columns(x: pd.Series) -> pd.Series:
    a = x.to_numpy(dtype=float)
    nan2 = (math.nan, math.nan)
    m = mean_ci(a, CI_LEVEL) if a.size >= 2 else nan2
    c = std_ci_chi2(a, CI_LEVEL) if a.size >= 2 else nan2
    k = std_ci_kurtosis(a, CI_LEVEL) if a.size >= 4 else nan2
    g2 = excess_kurtosis(a) if a.size >= 4 and a.std() > 0 else math.nan
    std = a.std(ddof=1) if a.size >= 2 else math.nan
    return pd.Series({"freq_mean_ci_lo_hz": m[0], "freq_mean_ci_hi_hz": m[1],
                      "freq_std_ci_lo_hz": k[0], "freq_std_ci_hi_hz": k[1],
                      "freq_std_chi2_lo_hz": c[0], "freq_std_chi2_hi_hz": c[1],
                      "freq_std_ci_rel_halfwidth": (k[1] - k[0]) / (2 * std) if std > 0 else math.nan,
                      "freq_excess_kurtosis": g2,
                      "n_for_1pct_sigma": float(n_for_std_precision(g2, 0.01, CI_LEVEL)) if math.isfinite(g2) else math.nan})


def summarise_monte_carlo(df: pd.DataFrame) -> pd.DataFrame:
    """``sweeps.summarise_angle_tolerance`` plus, per (half_width_deg, method, wsl), 95 %
    intervals of the frequency's mean (Student t) and standard deviation (kurtosis-corrected and
    chi-square, ``analysis.mc_stats``), its excess kurtosis, the relative half-width reached and
    ``n_for_1pct_sigma``: the samples a +-1 % (95 %) interval on sigma needs at that kurtosis."""
    base = summarise_angle_tolerance(df)
    ci = df.groupby(["half_width_deg", "method", "wsl"], sort=True)["freq_hz"].apply(_interval_columns).unstack()
    return base.merge(ci.reset_index(), on=["half_width_deg", "method", "wsl"], how="left", validate="1:1")
