"""Bloch oscillations (BOs) in a graded chain: localisation range, energy centre, BO period.

Paper Sec. III C-D (Figs. 4-5). A Wannier-Stark ladder (WSL) of eigenfrequencies spaced by
Delta f makes a wave packet oscillate with the Bloch period T_B = 1/Delta f; for a band edge
tilted by d f_b/d n per unit cell, Delta f ~ |d f_b/d n|. Definitions used here:

* **Particle energy** E_n(t): kinetic m v_n^2/2 plus half of the linearised potential
  k_j (u_j - u_{j+1})^2/2 of each adjacent contact (the whole end spring for particles 1 and N).
  At the paper's drive (dynamic force ~0.55 % of F0) the linearised potential differs from the
  Hertz one by < 1 %.
* **Localisation range**: the shortest run of consecutive particles holding at least
  ``fraction`` (default 90 %) of the time-averaged energy after the pulse has ended.
* **Energy centre** n_c(t) = sum_n n E_n / sum_n E_n (particles numbered 1..N).
* **BO period from the simulation**: 1 / the peak of the linearly detrended, Hann-windowed,
  zero-padded periodogram of n_c(t) after the pulse (``scipy.signal.periodogram``'s density,
  computed here with one real FFT for many records), searched in a band of slow frequencies and
  refined by a parabola through the log periodogram; uncertainty T^2 / (2 T_w), half the
  Rayleigh resolution 1/T_w of a record of length T_w, propagated to the period (the record,
  not the peak finder, limits it).
* **BO period from the eigenmodes**: the linear chain's modes i are excited with velocity
  amplitudes c_i = k_a phi_i(1) |U0(f_i)| / m (U0 the Fourier transform of the actuator
  displacement; exact after the pulse for the undamped Eq. 5, and the mass-proportional
  damping -m/tau u' decays all modes alike). The slow part of sum_n n E_n then carries lines
  at f_j - f_i with amplitude |c_i c_j X_ij|, X_ij = sum_n n phi_i(n) phi_j(n); the strongest
  line gives T_B = 1/Delta f of the dominant (usually adjacent) pair of excited modes.

Many chains of one length at once (a ``ChainStack``): ``bloch_stack``, re-exported here (the
modal response, energies, localisation ranges, periodograms and BO pairs as stacked arrays, for
the design search and the robust design, thousands of chains each).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, actuator_displacement
from ..physics.linear import Eigenmodes, eigenmodes
from .bloch_stack import (  # noqa: F401  (the many-chain versions, re-exported: bloch.<name> serves both)
    BOPeriods,
    _uniform_step,
    bo_pairs,
    bo_periods_from_centres,
    energy_centres,
    localisation_ranges,
    modal_response_stack,
    particle_energy_stack,
    uniform_transform,
)


def particle_energy(chain: Chain, u: NDArray[np.float64], v: NDArray[np.float64],
                    u0: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """E_n(t) in J, shape (n_t, N): kinetic plus the shared linearised contact potential."""
    u = np.atleast_2d(u)
    v = np.atleast_2d(v)
    if u.shape != v.shape or u.shape[1] != chain.n_particles:
        raise ValueError(f"u and v must be (n_t, {chain.n_particles}) for chain {chain.name!r}, "
                         f"got {u.shape} and {v.shape}")
    e = 0.5 * chain.mass * v**2
    pot = 0.5 * chain.k * (u[:, :-1] - u[:, 1:]) ** 2
    e[:, :-1] += 0.5 * pot
    e[:, 1:] += 0.5 * pot
    ua = -u[:, 0] if u0 is None else np.asarray(u0, float) - u[:, 0]
    e[:, 0] += 0.5 * chain.k_actuator * ua**2
    e[:, -1] += 0.5 * chain.k_wall * u[:, -1] ** 2
    return e


def localisation_range(energy: NDArray[np.float64], fraction: float = 0.9) -> tuple[int, int]:
    """(first, last) particle (1-based) of the shortest run holding >= ``fraction`` of the
    time-averaged energy; ties go to the run holding more energy. ``energy`` is (n_t, N)."""
    first, last = localisation_ranges(np.mean(np.atleast_2d(energy), axis=0)[None, :], fraction)
    return int(first[0]), int(last[0])


def energy_centre(energy: NDArray[np.float64]) -> NDArray[np.float64]:
    """n_c(t) = sum n E_n / sum E_n with particles numbered 1..N."""
    e = np.atleast_2d(energy)
    n = np.arange(1, e.shape[1] + 1)
    total = e.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (e @ n) / total, np.nan)


@dataclass(frozen=True)
class BOPeriod:
    period_s: float
    uncertainty_s: float
    freq_hz: float
    record_s: float


def bo_period_from_centre(t: NDArray[np.float64], centre: NDArray[np.float64], t_start_s: float,
                          f_min_hz: float = 100.0, f_max_hz: float = 3000.0,
                          pad_factor: int = 64) -> BOPeriod:
    """BO period from the periodogram peak of n_c(t) for t >= t_start_s (module docstring;
    ``bo_periods_from_centres`` of one record)."""
    p = bo_periods_from_centres(t, np.asarray(centre, float)[None, :], t_start_s, f_min_hz, f_max_hz, pad_factor)
    return BOPeriod(period_s=float(p.period_s[0]), uncertainty_s=float(p.uncertainty_s[0]), freq_hz=float(p.freq_hz[0]),
                    record_s=p.record_s)


def drive_spectrum(exc: Excitation, freq_hz: NDArray[np.float64], dt_s: float = 1e-6) -> NDArray[np.float64]:
    """|U0(f)| = |int u0(t) exp(-2 pi i f t) dt| in m s, by the rectangle rule on a grid of ``dt_s``
    over the excitation, at frequencies of any shape (``uniform_transform``)."""
    t = np.arange(0.0, exc.end_s + dt_s / 2, dt_s)
    h = _uniform_step(t, "drive_spectrum")
    return np.abs(uniform_transform(actuator_displacement(exc, t), h, 2 * np.pi * np.asarray(freq_hz, float))) * dt_s


@dataclass(frozen=True)
class ModalBO:
    """BO prediction from the linear eigenmodes (module docstring)."""

    period_s: float
    f_low_hz: float
    f_high_hz: float
    mode_low: int  # 0-based mode indices of the dominant pair
    mode_high: int
    excited_modes: NDArray[np.int64]  # modes with c_i >= 10 % of max, ascending in frequency
    mean_spacing_hz: float  # mean spacing of consecutive excited modes
    amplitude: NDArray[np.float64]  # c_i (m/s per m of drive), all modes


def modal_amplitudes(chain: Chain, exc: Excitation, modes: Eigenmodes | None = None) -> NDArray[np.float64]:
    """c_i = k_a |phi_i(1)| |U0(f_i)| / m, each mode's velocity amplitude after the pulse (m/s)."""
    modes = eigenmodes(chain) if modes is None else modes
    return chain.k_actuator * np.abs(modes.shapes[0]) * drive_spectrum(exc, modes.freq_hz) / chain.mass


def dominant_pair(c: NDArray[np.float64], modes: Eigenmodes) -> tuple[int, int]:
    """(low, high) 0-based indices of the dominant BO pair of one chain: argmax over i < j of
    |c_i c_j X_ij|, X_ij = sum_n n phi_i(n) phi_j(n) (the slow energy-centre line of the pair),
    c_i the modal amplitudes (:func:`modal_amplitudes`, or the same with a tabulated |U0|). The one
    single-chain chooser (the stacked one, :func:`bo_pairs`, is tested equal to it)."""
    n = np.arange(1, modes.shapes.shape[0] + 1)
    X = modes.shapes.T @ (n[:, None] * modes.shapes)  # X_ij = sum_n n phi_i phi_j
    A = np.abs(np.outer(c, c) * X)
    np.fill_diagonal(A, 0.0)
    i, j = np.unravel_index(int(np.argmax(np.triu(A))), A.shape)
    return (int(i), int(j)) if modes.freq_hz[i] < modes.freq_hz[j] else (int(j), int(i))


def bo_from_modes(chain: Chain, exc: Excitation, modes: Eigenmodes | None = None,
                  excited_fraction: float = 0.1) -> ModalBO:
    """Dominant line of the slow energy-centre spectrum predicted by the eigenmodes."""
    modes = eigenmodes(chain) if modes is None else modes
    c = modal_amplitudes(chain, exc, modes)
    lo, hi = dominant_pair(c, modes)
    df = float(modes.freq_hz[hi] - modes.freq_hz[lo])
    exc_idx = np.flatnonzero(c >= excited_fraction * c.max())
    spacing = float(np.mean(np.diff(modes.freq_hz[exc_idx]))) if exc_idx.size > 1 else float("nan")
    return ModalBO(period_s=1.0 / df, f_low_hz=float(modes.freq_hz[lo]), f_high_hz=float(modes.freq_hz[hi]),
                   mode_low=int(lo), mode_high=int(hi), excited_modes=exc_idx,
                   mean_spacing_hz=spacing, amplitude=c)


def modal_response(chain: Chain, exc: Excitation, damping_tau_s: float | None,
                   t: NDArray[np.float64], modes: Eigenmodes | None = None,
                   dt_quad_s: float = 1e-6) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(u, v), each (n_t, N), of the linearised damped chain at times t >= exc.end_s.

    Eq. (5) with the end springs and the damping -m/tau u' decouples into modes i
    (M = m I, K phi_i = m omega_i^2 phi_i): q_i'' + 2 gamma q_i' + omega_i^2 q_i = k_a phi_i(1) u0/m,
    gamma = 1/(2 tau). Once the pulse is over, q_i(t) = Im[Z_i e^{(-gamma + i w_i) t}] / (m w_i)
    with w_i = sqrt(omega_i^2 - gamma^2) and Z_i = int k_a phi_i(1) u0(s) e^{(gamma - i w_i) s} ds
    (trapezoid rule on ``dt_quad_s``). This is the fast path of the design search; the tests
    check it against ``dynamics.simulate`` with ``contact="linear"``.
    """
    t = np.asarray(t, dtype=float)
    if t.size and t.min() < exc.end_s - 1e-12:
        raise ValueError(f"modal_response is valid after the pulse only (t >= {exc.end_s:.6g} s), "
                         f"got t[0] = {t.min():.6g} s. Fix: pass later times or use dynamics.simulate.")
    modes = eigenmodes(chain) if modes is None else modes
    gamma = 0.0 if damping_tau_s is None else 0.5 / damping_tau_s
    w = np.sqrt((2 * np.pi * modes.freq_hz) ** 2 - gamma**2)
    s = np.arange(0.0, exc.end_s + dt_quad_s / 2, dt_quad_s)
    u0 = actuator_displacement(exc, s)
    kern = np.exp(np.outer(gamma - 1j * w, s)) * u0
    Z = chain.k_actuator * modes.shapes[0] * np.trapezoid(kern, s, axis=1)
    lam = -gamma + 1j * w
    ph = np.exp(np.outer(t, lam))  # (n_t, modes)
    q = np.imag(ph * Z) / (chain.mass * w)
    qd = np.imag(ph * (Z * lam)) / (chain.mass * w)
    return q @ modes.shapes.T, qd @ modes.shapes.T


@dataclass(frozen=True)
class BOAnalysis:
    loc_first: int
    loc_last: int
    period: BOPeriod
    modal: ModalBO
    centre: NDArray[np.float64]
    energy: NDArray[np.float64]


class Response(Protocol):
    """A run's record on its time grid: t (n_t,), s; u and v (n_t, N), m and m/s; u0 (n_t,) the
    actuator's displacement, m, or None (then 0). ``integrate.Simulation`` is one;
    :class:`Record` holds arrays from elsewhere (the modal response, a file)."""

    t: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    u0: NDArray[np.float64] | None


@dataclass(frozen=True)
class Record:
    """A :class:`Response` of plain arrays."""

    t: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    u0: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class BOWindow:
    """How a pulse response is read: the energy share ``fraction`` that defines the localisation
    range, the band [f_min_hz, f_max_hz] (Hz) searched for the oscillation of the energy centre,
    and the start of the analysis ``t_start_s`` (s; None: the end of the pulse, ``exc.end_s``)."""

    fraction: float = 0.9
    f_min_hz: float = 100.0
    f_max_hz: float = 3000.0
    t_start_s: float | None = None


def analyse(chain: Chain, exc: Excitation, response: Response, window: BOWindow = BOWindow()) -> BOAnalysis:
    """Localisation range, energy centre and BO period (both ways) of one GMSP response."""
    t = response.t
    t0 = exc.end_s if window.t_start_s is None else window.t_start_s
    e = particle_energy(chain, response.u, response.v, response.u0)
    sel = np.asarray(t) >= t0
    first, last = localisation_range(e[sel], window.fraction)
    centre = energy_centre(e)
    period = bo_period_from_centre(t, centre, t0, window.f_min_hz, window.f_max_hz)
    return BOAnalysis(loc_first=first, loc_last=last, period=period,
                      modal=bo_from_modes(chain, exc), centre=centre, energy=e)


def energy_fraction(energy: NDArray[np.float64], first: int, last: int) -> float:
    """Share of the time-averaged energy held by particles first..last (1-based, inclusive)."""
    e = np.mean(np.atleast_2d(energy), axis=0)
    return float(e[first - 1:last].sum() / e.sum())


def bo_row(chain: Chain, exc: Excitation, response: Response, window: BOWindow = BOWindow(),
           paper_range: tuple[int, int] | None = None, other_fractions: tuple[float, ...] = ()) -> dict[str, float]:
    """One row of ``results/tables/bloch_oscillations.csv`` (without the labels) from the end of
    the pulse on (``window.t_start_s`` is not used); the localisation range is also given for each
    of ``other_fractions`` (loc_first_80, ...) and, with ``paper_range`` (first, last particle),
    the energy share there."""
    fraction = window.fraction
    t = response.t
    r = analyse(chain, exc, response, replace(window, t_start_s=None))
    sel = np.asarray(t) >= exc.end_s
    row = {
        "loc_first_particle": r.loc_first, "loc_last_particle": r.loc_last,
        "loc_energy_fraction": fraction,
        "bo_period_s": r.period.period_s, "bo_period_uncertainty_s": r.period.uncertainty_s,
        "bo_period_eigen_s": r.modal.period_s,
        "eigen_pair_f_low_hz": r.modal.f_low_hz, "eigen_pair_f_high_hz": r.modal.f_high_hz,
        "excited_modes_mean_spacing_hz": r.modal.mean_spacing_hz,
        "n_excited_modes": int(r.modal.excited_modes.size),
        "centre_mean_particle": float(np.nanmean(r.centre[sel])),
        "centre_std_particles": float(np.nanstd(r.centre[sel])),
        "analysis_start_s": float(exc.end_s), "analysis_record_s": r.period.record_s,
    }
    for fr in other_fractions:
        a, b = localisation_range(r.energy[sel], float(fr))
        row[f"loc_first_{round(100 * fr):d}"], row[f"loc_last_{round(100 * fr):d}"] = a, b
    if paper_range is not None:
        row["energy_fraction_in_paper_range"] = energy_fraction(r.energy[sel], *paper_range)
    return row
