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
* **BO period from the simulation**: 1 / the peak of the Hann-windowed, zero-padded periodogram
  (``scipy.signal.periodogram``) of n_c(t) after the pulse, searched in a band of slow
  frequencies; uncertainty T^2 / (2 T_w), half the Rayleigh resolution 1/T_w of a record of
  length T_w, propagated to the period (the record, not the peak finder, limits it).
* **BO period from the eigenmodes**: the linear chain's modes i are excited with velocity
  amplitudes c_i = k_a phi_i(1) |U0(f_i)| / m (U0 the Fourier transform of the actuator
  displacement; exact after the pulse for the undamped Eq. 5, and the mass-proportional
  damping -m/tau u' decays all modes alike). The slow part of sum_n n E_n then carries lines
  at f_j - f_i with amplitude |c_i c_j X_ij|, X_ij = sum_n n phi_i(n) phi_j(n); the strongest
  line gives T_B = 1/Delta f of the dominant (usually adjacent) pair of excited modes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy
from numpy.typing import NDArray

from ..physics.chain import Chain
from ..physics.excitation import Excitation, actuator_displacement
from ..physics.linear import Eigenmodes, eigenmodes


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
    if not 0 < fraction <= 1:
        raise ValueError(f"bloch.fraction must lie in (0, 1], got {fraction!r}")
    e = np.mean(np.atleast_2d(energy), axis=0)
    total = e.sum()
    if not total > 0:
        raise ValueError("localisation_range: no energy in the record (all zero)")
    c = np.concatenate(([0.0], np.cumsum(e)))
    n = e.size
    for width in range(1, n + 1):
        sums = c[width:] - c[:-width]  # run starting at particle s+1 of this width
        ok = np.flatnonzero(sums >= fraction * total * (1 - 1e-12))
        if ok.size:
            s = int(ok[np.argmax(sums[ok])])
            return s + 1, s + width
    return 1, n  # pragma: no cover - width n always holds everything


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
    """BO period from the periodogram peak of n_c(t) for t >= t_start_s (module docstring)."""
    t = np.asarray(t, float)
    sel = t >= t_start_s
    if sel.sum() < 16:
        raise ValueError(f"bo_period_from_centre: fewer than 16 samples after t_start_s={t_start_s!r} s "
                         f"(record ends at {t[-1]!r} s). Fix: simulate longer.")
    x = np.asarray(centre, float)[sel]
    dt = float(np.median(np.diff(t)))
    record = dt * x.size
    if f_min_hz < 1.0 / record:
        raise ValueError(f"bo_period_from_centre: f_min_hz={f_min_hz!r} Hz is below the resolution "
                         f"1/T_w = {1 / record:.4g} Hz of a {record:.4g} s record. Fix: simulate "
                         "longer or raise f_min_hz.")
    nfft = int(2 ** math.ceil(math.log2(x.size * pad_factor)))
    f, p = scipy.signal.periodogram(x, fs=1.0 / dt, window="hann", nfft=nfft, detrend="linear")
    band = (f >= f_min_hz) & (f <= f_max_hz)
    if not band.any():
        raise ValueError(f"bo_period_from_centre: no frequencies in [{f_min_hz}, {f_max_hz}] Hz")
    idx = np.flatnonzero(band)
    i = int(idx[np.argmax(p[idx])])
    fp = float(f[i])
    if 0 < i < f.size - 1:  # parabolic refinement on the log periodogram
        a, b, c = np.log(p[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        if den < 0:
            fp += float(0.5 * (a - c) / den) * float(f[1] - f[0])
    period = 1.0 / fp
    return BOPeriod(period_s=period, uncertainty_s=period**2 / (2.0 * record), freq_hz=fp,
                    record_s=record)


def drive_spectrum(exc: Excitation, freq_hz: NDArray[np.float64], dt_s: float = 1e-6) -> NDArray[np.float64]:
    """|U0(f)| = |int u0(t) exp(-2 pi i f t) dt| in m s, by quadrature over the excitation."""
    t = np.arange(0.0, exc.end_s + dt_s / 2, dt_s)
    u0 = actuator_displacement(exc, t)
    ph = np.exp(-2j * np.pi * np.outer(np.asarray(freq_hz, float), t))
    return np.abs(ph @ u0) * dt_s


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


def bo_from_modes(chain: Chain, exc: Excitation, modes: Eigenmodes | None = None,
                  excited_fraction: float = 0.1) -> ModalBO:
    """Dominant line of the slow energy-centre spectrum predicted by the eigenmodes."""
    modes = eigenmodes(chain) if modes is None else modes
    c = modal_amplitudes(chain, exc, modes)
    n = np.arange(1, chain.n_particles + 1)
    X = modes.shapes.T @ (n[:, None] * modes.shapes)  # X_ij = sum_n n phi_i phi_j
    A = np.abs(np.outer(c, c) * X)
    np.fill_diagonal(A, 0.0)
    i, j = np.unravel_index(int(np.argmax(np.triu(A))), A.shape)
    lo, hi = (i, j) if modes.freq_hz[i] < modes.freq_hz[j] else (j, i)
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


def analyse(chain: Chain, exc: Excitation, t: NDArray[np.float64], u: NDArray[np.float64],
            v: NDArray[np.float64], u0: NDArray[np.float64] | None = None, fraction: float = 0.9,
            f_min_hz: float = 100.0, f_max_hz: float = 3000.0,
            t_start_s: float | None = None) -> BOAnalysis:
    """Localisation range, energy centre and BO period (both ways) of one GMSP response.

    The analysis window starts at the end of the pulse (``exc.end_s``) unless given.
    """
    t0 = exc.end_s if t_start_s is None else t_start_s
    e = particle_energy(chain, u, v, u0)
    sel = np.asarray(t) >= t0
    first, last = localisation_range(e[sel], fraction)
    centre = energy_centre(e)
    period = bo_period_from_centre(t, centre, t0, f_min_hz, f_max_hz)
    return BOAnalysis(loc_first=first, loc_last=last, period=period,
                      modal=bo_from_modes(chain, exc), centre=centre, energy=e)


def energy_fraction(energy: NDArray[np.float64], first: int, last: int) -> float:
    """Share of the time-averaged energy held by particles first..last (1-based, inclusive)."""
    e = np.mean(np.atleast_2d(energy), axis=0)
    return float(e[first - 1:last].sum() / e.sum())


def bo_row(chain: Chain, exc: Excitation, t: NDArray[np.float64], u: NDArray[np.float64],
           v: NDArray[np.float64], u0: NDArray[np.float64] | None = None, fraction: float = 0.9,
           f_min_hz: float = 100.0, f_max_hz: float = 3000.0,
           paper_range: tuple[int, int] | None = None,
           other_fractions: tuple[float, ...] = ()) -> dict[str, float]:
    """One row of ``results/tables/bloch_oscillations.csv`` (without the labels); the
    localisation range is also given for each of ``other_fractions`` (loc_first_80, ...)."""
    r = analyse(chain, exc, t, u, v, u0, fraction, f_min_hz, f_max_hz)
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
