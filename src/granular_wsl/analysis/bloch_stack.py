"""Bloch-oscillation analysis of many chains at once (``analysis.bloch`` for a ChainStack).

The design search and the robust design evaluate thousands of linear chains of one length under
one pulse. The functions below are the ones above for a ChainStack (M chains, StackedModes), with
arrays of M results. Their sums over uniform grids (the pulse transforms, the modal response at
the samples) use e^{z (t0 + (aB + b) h)} = e^{z (t0 + aBh)} e^{z bh}: two tables of about sqrt(n)
exponentials per mode and one product per sample instead of a transcendental per sample (SciPy's
complex exp costs ~0.1 us per value here). Each factor is correct to an ulp, so a value carries
a few ulp more than a direct exponential, and both carry the rounding of the phase w t itself
(~1e-13 rad at the 30 ms of the design search); tests compare with the functions above.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..physics.excitation import Excitation, actuator_displacement
from ..physics.linear import ChainStack, StackedModes


_BLOCK = 64  # b of the split k = a B + b


def _block_tables(rate: NDArray[np.complex128], t0: float, h: float, n: int
                  ) -> tuple[tuple[NDArray[np.float64], NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """The real and imaginary parts of E_a (A, F) and E_b (B, F), E_a[a] = e^{rate (t0 + a B h)},
    E_b[b] = e^{rate b h}, A B >= n, so that e^{rate (t0 + k h)} = E_a[k // B] E_b[k % B]; by the
    real exp, cos and sin (faster than the complex exp), each part a contiguous array."""
    n_a = -(-int(n) // _BLOCK)

    def table(times: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        re, im = np.multiply.outer(times, rate.real), np.multiply.outer(times, rate.imag)
        mag = np.exp(re)
        return mag * np.cos(im), mag * np.sin(im)

    return table(t0 + np.arange(n_a) * (_BLOCK * h)), table(np.arange(_BLOCK) * h)


def _uniform_step(t: NDArray[np.float64], what: str) -> float:
    """The step h of a uniform grid t (t_k = t_0 + k h to 1e-9 of a step), else ValueError."""
    h = float(t[-1] - t[0]) / (t.size - 1)
    if not (h > 0 and np.max(np.abs(t - (t[0] + np.arange(t.size) * h))) <= 1e-9 * h):
        raise ValueError(f"{what}: the times must be a uniform grid (numpy.arange), got steps from "
                         f"{np.min(np.diff(t)):.6g} to {np.max(np.diff(t)):.6g} s")
    return h


def uniform_transform(g: NDArray[np.float64], h: float, omega: NDArray[np.float64]) -> NDArray[np.complex128]:
    """sum_k g_k e^{-i omega k h} for every omega (any shape): the samples cut into blocks of B, one
    matrix product with the table e^{-i omega b h}, then the sum over the blocks with e^{-i omega a B h}."""
    w = np.asarray(omega, dtype=float)
    (ca, sa), (cb, sb) = _block_tables(-1j * w.ravel(), 0.0, float(h), g.size)
    blocks = np.zeros(ca.shape[0] * _BLOCK)
    blocks[:g.size] = g
    blocks = blocks.reshape(ca.shape[0], _BLOCK)
    re, im = blocks @ cb, blocks @ sb  # (A, F): sum_b g e^{-i omega b h}
    return (np.sum(ca * re - sa * im, axis=0) + 1j * np.sum(ca * im + sa * re, axis=0)).reshape(w.shape)


def modal_response_stack(stack: ChainStack, modes: StackedModes, exc: Excitation, damping_tau_s: float | None,
                         t: NDArray[np.float64], dt_quad_s: float = 1e-6
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(u, v), each (M, N, n_t), particles before times: ``modal_response`` of every chain of
    ``stack`` at the uniform times ``t`` (after the pulse); Z_i by the trapezoid rule on
    ``dt_quad_s`` as there."""
    t = np.asarray(t, dtype=float)
    if t.size and t.min() < exc.end_s - 1e-12:
        raise ValueError(f"modal_response_stack is valid after the pulse only (t >= {exc.end_s:.6g} s), "
                         f"got t[0] = {t.min():.6g} s. Fix: pass later times or use dynamics.simulate.")
    h = _uniform_step(t, "modal_response_stack")
    gamma = 0.0 if damping_tau_s is None else 0.5 / damping_tau_s
    w = np.sqrt((2 * np.pi * modes.freq_hz) ** 2 - gamma**2)  # (M, N)
    s = np.arange(0.0, exc.end_s + dt_quad_s / 2, dt_quad_s)
    ds = np.diff(s)
    weight = np.zeros(s.size)
    weight[:-1] += ds / 2
    weight[1:] += ds / 2
    g = uniform_transform(weight * actuator_displacement(exc, s) * np.exp(gamma * s), _uniform_step(s, "quadrature"), w)
    Z = stack.k_actuator * modes.shapes[:, 0, :] * g  # (M, N): the modal forcing of modal_response
    lam = -gamma + 1j * w
    m, n = lam.shape
    (ar, ai), (br, bi) = _block_tables(lam.ravel(), float(t[0]), h, t.size)  # (A, M N), (B, M N)
    ar, ai = (x.T.reshape(m, n, -1, 1) for x in (ar, ai))  # (M, N, A, 1)
    br, bi = (x.T.reshape(m, n, 1, -1) for x in (br, bi))  # (M, N, 1, B)
    scale = stack.mass * w

    def response(coef: NDArray[np.complex128]) -> NDArray[np.float64]:
        """Im(coef e^{lam t}) / (m w) of every mode at every time, taken to the particles (M, N, n_t)."""
        c = coef / scale
        cr, ci = c.real[:, :, None, None], c.imag[:, :, None, None]
        xr, xi = ar * cr - ai * ci, ar * ci + ai * cr  # coef e^{lam (t0 + a B h)}
        q = xr * bi
        q += xi * br  # Im(x e^{lam b h})
        return modes.shapes @ q.reshape(m, n, -1)[:, :, :t.size]

    return response(Z), response(Z * lam)


def particle_energy_stack(stack: ChainStack, u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """``particle_energy`` (actuator at rest) of every chain, u and v (M, N, n_t): (M, N, n_t), J
    (in place where it can: these are the largest arrays of the design search)."""
    e = np.multiply(v, v)
    e *= 0.5 * stack.mass
    half_pot = np.subtract(u[:, :-1], u[:, 1:])  # each particle's half of 1/2 k (u_j - u_j+1)^2
    half_pot *= half_pot
    half_pot *= 0.25 * stack.k[:, :, None]
    e[:, :-1] += half_pot
    e[:, 1:] += half_pot
    e[:, 0] += 0.5 * stack.k_actuator * u[:, 0] ** 2
    e[:, -1] += 0.5 * stack.k_wall * u[:, -1] ** 2
    return e


def localisation_ranges(mean_energy: NDArray[np.float64], fraction: float = 0.9
                        ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """``localisation_range`` of each row of the time-averaged energies (M, N): (first, last),
    1-based, each (M,)."""
    if not 0 < fraction <= 1:
        raise ValueError(f"bloch.fraction must lie in (0, 1], got {fraction!r}")
    e = np.asarray(mean_energy, dtype=float)
    total = e.sum(axis=1)
    if not np.all(total > 0):
        raise ValueError(f"localisation_ranges: no energy in the record of chain {int(np.argmin(total > 0))} (all zero)")
    c = np.concatenate((np.zeros((e.shape[0], 1)), np.cumsum(e, axis=1)), axis=1)
    first = np.zeros(e.shape[0], dtype=np.int64)
    last = np.zeros(e.shape[0], dtype=np.int64)
    todo = np.ones(e.shape[0], dtype=bool)
    need = (fraction * total * (1 - 1e-12))[:, None]
    for width in range(1, e.shape[1] + 1):
        sums = c[:, width:] - c[:, :-width]
        ok = sums >= need
        hit = todo & ok.any(axis=1)
        s = np.argmax(np.where(ok, sums, -np.inf), axis=1)  # the run holding most, the first on a tie
        first[hit], last[hit] = s[hit] + 1, s[hit] + width
        todo &= ~hit
        if not todo.any():
            break
    return first, last


def energy_centres(energy: NDArray[np.float64]) -> NDArray[np.float64]:
    """``energy_centre`` of every chain: energy (M, N, n_t) -> (M, n_t)."""
    n = np.arange(1, energy.shape[1] + 1, dtype=float)
    total = energy.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, (n @ energy) / total, np.nan)


@dataclass(frozen=True)
class BOPeriods:
    """``BOPeriod`` of M records, each field (M,)."""

    period_s: NDArray[np.float64]
    uncertainty_s: NDArray[np.float64]
    freq_hz: NDArray[np.float64]
    record_s: float


def bo_periods_from_centres(t: NDArray[np.float64], centres: NDArray[np.float64], t_start_s: float,
                            f_min_hz: float = 100.0, f_max_hz: float = 3000.0, pad_factor: int = 64) -> BOPeriods:
    """``bo_period_from_centre`` of every row of ``centres`` (M, n_t). The periodogram of each
    record: linear trend removed (least squares), periodic Hann window, zero padded to nfft, one
    real FFT, one-sided density; as ``scipy.signal.periodogram`` computes it, in another order of
    the same operations (tests compare)."""
    t = np.asarray(t, float)
    sel = t >= t_start_s
    if sel.sum() < 16:
        raise ValueError(f"bo_period_from_centre: fewer than 16 samples after t_start_s={t_start_s!r} s "
                         f"(record ends at {t[-1]!r} s). Fix: simulate longer.")
    x = np.ascontiguousarray(np.asarray(centres, float)[:, sel])  # rows contiguous: each row sums alike alone or stacked
    n = x.shape[1]
    dt = float(np.median(np.diff(t)))
    record = dt * n
    if f_min_hz < 1.0 / record:
        raise ValueError(f"bo_period_from_centre: f_min_hz={f_min_hz!r} Hz is below the resolution "
                         f"1/T_w = {1 / record:.4g} Hz of a {record:.4g} s record. Fix: simulate "
                         "longer or raise f_min_hz.")
    nfft = int(2 ** math.ceil(math.log2(n * pad_factor)))
    fs = 1.0 / dt
    f = np.fft.rfftfreq(nfft, 1.0 / fs)
    idx = np.flatnonzero((f >= f_min_hz) & (f <= f_max_hz))
    if not idx.size:
        raise ValueError(f"bo_period_from_centre: no frequencies in [{f_min_hz}, {f_max_hz}] Hz")
    k = np.arange(n) - (n - 1) / 2.0
    xm = x - x.mean(axis=1, keepdims=True)
    trend = (xm * k).sum(axis=1) / (k @ k)  # row by row (a matrix-vector product mixes the rows)
    window = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)  # periodic Hann
    lo, hi = max(int(idx[0]) - 1, 0), min(int(idx[-1]) + 2, f.size)  # the band and one bin either side
    spec = np.fft.rfft((xm - trend[:, None] * k) * window, nfft, axis=1)[:, lo:hi]
    p = (spec.real**2 + spec.imag**2) * (2.0 / (fs * float(window @ window)))
    if lo == 0:
        p[:, 0] /= 2.0
    if hi == f.size and nfft % 2 == 0:
        p[:, -1] /= 2.0
    band = p[:, idx - lo]
    i = idx[np.argmax(band, axis=1)]
    fp = f[i].astype(float)
    inner = (i > 0) & (i < f.size - 1)
    rows = np.flatnonzero(inner)
    j = i[rows] - lo
    a, b, c = (np.log(p[rows, j + d] + 1e-300) for d in (-1, 0, 1))
    den = a - 2 * b + c
    with np.errstate(invalid="ignore", divide="ignore"):
        shift = np.where(den < 0, 0.5 * (a - c) / den, 0.0)
    fp[rows] += shift * float(f[1] - f[0])
    period = 1.0 / fp
    return BOPeriods(period_s=period, uncertainty_s=period**2 / (2.0 * record), freq_hz=fp, record_s=record)


def bo_pairs(stack: ChainStack, modes: StackedModes, spectrum: NDArray[np.float64]
             ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(low, high) mode indices (M,) of the dominant BO pair of each chain, the selection of
    ``bo_from_modes`` (argmax |c_i c_j X_ij| over i < j) with c_i = k_a |phi_i(1)| |U0(f_i)| / m;
    ``spectrum`` (M, N) is |U0| at the chains' mode frequencies (``drive_spectra``)."""
    c = stack.k_actuator * np.abs(modes.shapes[:, 0, :]) * spectrum / stack.mass
    n = np.arange(1, stack.n_particles + 1, dtype=float)
    X = np.swapaxes(modes.shapes, 1, 2) @ (n[None, :, None] * modes.shapes)
    A = np.abs(c[:, :, None] * c[:, None, :] * X) * np.triu(np.ones((n.size, n.size)), 1)
    flat = np.argmax(A.reshape(A.shape[0], -1), axis=1)
    i, j = np.divmod(flat, n.size)
    rows = np.arange(i.size)
    swap = modes.freq_hz[rows, i] >= modes.freq_hz[rows, j]
    return np.where(swap, j, i), np.where(swap, i, j)
