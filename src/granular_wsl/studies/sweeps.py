"""Studies beyond the paper: angle tolerance and drive amplitude of the WSL states.

Angle tolerance. The experiment sets contact angles "with a resolution as small as 2.5 deg"
(paper Sec. II). We read that as each angle being off by an error uniform in +-1.25 deg
(half the resolution), independent from contact to contact and seeded (``angle_errors``). The
Monte Carlo itself is ``studies.monte_carlo``; here are its summaries (``summarise_angle_tolerance``,
``wsl_covariance``).

Drive amplitude. A GMSP centred on one WSL's linear frequency, of growing amplitude A. After
the pulse has passed, the chain rings at the WSL frequency; the ring-down spectrum on the
WSL's particles gives the (amplitude-dependent) WSL frequency, the energy fraction on those
particles its localisation. Contact j opens when its overlap delta_j + u_j - u_{j+1} reaches
zero, i.e. when the dynamic strain x_j = (u_j - u_{j+1}) / delta_j reaches -1 (Eq. 4, [.]_+).
For a single precompressed Hertz contact the Lindstedt-Poincare (Landau) frequency shift of
F/F0 = (1 + x)^(3/2) - 1 = 3/2 (x + x^2/4 - x^3/24 + ...) is
dw/w = (3 a3 / 8 - 5 a2^2 / 12) X^2 = -(1/64 + 5/192) X^2 = -X^2/24 for strain amplitude X:
softening, quadratic in the amplitude; ``landau_shift`` gives it for comparison.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import NDArray

from ..analysis.wsl import localisation
from ..analysis.wsl_tracking import WSLReference
from ..integrate.base import Solver
from ..integrate.ivp import simulate, simulate_batch
from ..physics.chain import Chain
from ..physics.excitation import GaussianPulse
from ..physics.motion import Model, wall_force

__all__ = ["ringdown_frequency", "gmsp_runs",
           "amplitude_point", "opening_amplitude", "landau_shift"]


def ringdown_frequency(t: NDArray[np.float64], v: NDArray[np.float64], t_start_s: float,
                       f_guess_hz: float, particles: Sequence[int], search_rel: float = 0.05,
                       pad: int = 8) -> tuple[float, float, float]:
    """(peak frequency Hz, energy fraction on ``particles``, participation) of a ring-down.

    The record from ``t_start_s`` on is Hann-windowed and zero-padded ``pad`` times
    (scipy.signal.periodogram); the PSD summed over ``particles`` (1-based) is searched within
    f_guess (1 +- search_rel) and refined by a parabola through log PSD at the top three bins.
    Localisation: time-averaged v^2 per particle over the same window.
    """
    t = np.asarray(t, float)
    sel = t >= t_start_s
    vv = np.asarray(v, float)[sel]
    if vv.shape[0] < 64:
        raise ValueError(f"ring-down window from {t_start_s!r} s leaves {vv.shape[0]} samples; "
                         "lengthen sweeps.*.ringdown_s")
    dt = float(t[1] - t[0])
    on = [j - 1 for j in particles]
    f, p = scipy.signal.periodogram(vv[:, on], fs=1.0 / dt, window="hann", nfft=pad * vv.shape[0], axis=0, detrend=False)
    s = p.sum(axis=1)
    band = np.flatnonzero(np.abs(f / f_guess_hz - 1.0) <= search_rel)
    if band.size < 3:
        raise ValueError(f"search band around {f_guess_hz:.6g} Hz holds {band.size} bins; widen search_rel")
    i = int(band[np.argmax(s[band])])
    shift = 0.0
    if 0 < i < s.size - 1 and np.all(s[i - 1:i + 2] > 0):
        a, b, c = np.log(s[i - 1:i + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
    energy = (vv**2).mean(axis=0)
    _, pn, _ = localisation(energy, 0.5)
    return float(f[i] + shift * (f[1] - f[0])), float(energy[on].sum() / energy.sum()), pn


def gmsp_runs(chains: Sequence[Chain], freqs_hz: Sequence[float], amplitude_m: float | Sequence[float],
              model: Model, solver: Solver, fwhm_s: float, ringdown_s: float,
              need_u: bool = False) -> tuple[list[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]], str]:
    """Simulate one GMSP per chain (centre ``freqs_hz[i]``), long enough for a ring-down of
    ``ringdown_s`` after the pulse. Returns [(t, v, u or None)] and the path used.

    With the compiled DOP853 (``dop853-numba``) and ``need_u=False`` all chains go through
    ``integrate.simulate_batch`` in one call; otherwise one ``integrate.simulate`` per chain.
    """
    amps = np.broadcast_to(np.asarray(amplitude_m, dtype=float), (len(chains),))
    excs = [GaussianPulse(float(a), float(f), fwhm_s) for a, f in zip(amps, freqs_hz)]
    duration = excs[0].end_s + ringdown_s
    if solver.method == "dop853-numba" and not need_u:
        res = simulate_batch(list(chains), excs, model, solver, duration)
        return [(res.t, res.v[m], None) for m in range(len(chains))], f"simulate_batch({solver.method})"
    out = []
    for c, e in zip(chains, excs):
        sim = simulate(c, e, model, solver, duration)
        out.append((sim.t, sim.v, sim.u))
    return out, f"simulate({solver.method})"


def amplitude_point(chain: Chain, ref: WSLReference, label: str, amplitude_m: float, model: Model,
                    solver: Solver, fwhm_s: float, ringdown_s: float) -> dict[str, float | str]:
    """One point of the drive-amplitude sweep: GMSP at WSL ``label``'s linear frequency.

    Keys: wsl, amplitude_m, freq_linear_hz, freq_hz (ring-down peak), rel_shift_vs_linear,
    pair_energy_fraction, participation, max_tensile_strain (max over t, j of -x_j; the
    contact opens at 1), max_compressive_strain, strain_contact (1-based contact of the max
    tensile strain), open_fraction (fraction of samples with any contact open),
    max_wall_force_N (max |f_wall|, the transmitted dynamic force), integrator, resolution_hz.
    """
    w = ref.index(label)
    f_lin = float(ref.freq_hz[w])
    runs, path = gmsp_runs([chain], [f_lin], amplitude_m, model, solver, fwhm_s, ringdown_s, need_u=True)
    t, v, u = runs[0]
    assert u is not None
    t_start = GaussianPulse(amplitude_m, f_lin, fwhm_s).end_s
    f, frac, pn = ringdown_frequency(t, v, t_start, f_lin, ref.peak_particles[w])
    x = (u[:, :-1] - u[:, 1:]) / chain.delta  # dynamic strain of each Hertz contact
    tens = -x
    j = int(np.argmax(tens.max(axis=0)))
    f_wall = wall_force(chain, u[:, -1], model)
    return {"wsl": label, "amplitude_m": float(amplitude_m), "freq_linear_hz": f_lin, "freq_hz": f,
            "rel_shift_vs_linear": f / f_lin - 1.0, "pair_energy_fraction": frac, "participation": pn,
            "max_tensile_strain": float(tens.max()), "max_compressive_strain": float(x.max()),
            "strain_contact": j + 1, "open_fraction": float(np.mean(np.any(x <= -1.0, axis=1))),
            "max_wall_force_N": float(np.max(np.abs(f_wall))), "integrator": path,
            "resolution_hz": 1.0 / ringdown_s}


def opening_amplitude(amplitude_m: Sequence[float], max_tensile_strain: Sequence[float]) -> dict[str, float]:
    """Where contacts start to open (max tensile strain = 1), two estimates, in m.

    ``linear_estimate_m``: A / strain at the smallest amplitude (strain is linear in A there);
    ``interpolated_m``: linear interpolation between the last sampled amplitude below 1 and the
    first at or above 1 (NaN if the sweep never reaches 1).
    """
    a = np.asarray(amplitude_m, float)
    s = np.asarray(max_tensile_strain, float)
    order = np.argsort(a)
    a, s = a[order], s[order]
    if a.size == 0 or s[0] <= 0:
        raise ValueError("opening_amplitude needs at least one amplitude with a positive strain")
    interp = math.nan
    above = np.flatnonzero(s >= 1.0)
    if above.size:
        k = int(above[0])
        if k == 0:
            interp = float(a[0] / s[0])
        else:
            interp = float(np.interp(1.0, [s[k - 1], s[k]], [a[k - 1], a[k]]))
    return {"linear_estimate_m": float(a[0] / s[0]), "interpolated_m": interp}


def landau_shift(strain_amplitude: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """Relative frequency shift -X^2/24 of one precompressed Hertz contact at strain amplitude X
    (module docstring; valid for X << 1)."""
    x = np.asarray(strain_amplitude, float)
    return -(x**2) / 24.0


def opening_scale(chain: Chain, ref: WSLReference, label: str, model: Model, solver: Solver,
                  fwhm_s: float, ringdown_s: float, probe_m: float = 1e-9) -> float:
    """Linear estimate of the drive amplitude (m) at which a contact opens under a GMSP at WSL
    ``label``: probe_m / (max tensile strain at probe_m). The sweep's ``drive`` is A over it."""
    p = amplitude_point(chain, ref, label, probe_m, model, solver, fwhm_s, ringdown_s)
    return opening_amplitude([probe_m], [float(p["max_tensile_strain"])])["linear_estimate_m"]


def summarise_angle_tolerance(df: pd.DataFrame) -> pd.DataFrame:
    """Per (half_width_deg, method, wsl): n, mean/std/quantiles of freq_hz and rel_shift,
    mean pair_energy_fraction, min MAC (how well the tracking held)."""
    g = df.groupby(["half_width_deg", "method", "wsl"], sort=True)
    out = g.agg(n=("freq_hz", "size"), freq_nominal_hz=("freq_nominal_hz", "first"),
                freq_mean_hz=("freq_hz", "mean"), freq_std_hz=("freq_hz", "std"),
                freq_p05_hz=("freq_hz", lambda x: float(np.quantile(x, 0.05))),
                freq_p95_hz=("freq_hz", lambda x: float(np.quantile(x, 0.95))),
                rel_shift_std=("rel_shift", "std"),
                pair_energy_fraction_mean=("pair_energy_fraction", "mean"),
                pair_energy_fraction_p05=("pair_energy_fraction", lambda x: float(np.quantile(x, 0.05))),
                mac_min=("mac", "min")).reset_index()
    return out


def summarise_amplitude(df: pd.DataFrame) -> pd.DataFrame:
    """Per WSL: where contacts start to open (two estimates, m) and the largest closed-contact
    frequency shift and localisation change of the sweep."""
    rows = []
    for label, d in df.sort_values("amplitude_m").groupby("wsl", sort=True):
        op = opening_amplitude(d["amplitude_m"], d["max_tensile_strain"])
        closed = d[d["max_tensile_strain"] < 1.0]
        last = closed.iloc[-1] if len(closed) else d.iloc[0]
        rows.append({"wsl": label, "freq_linear_hz": float(d["freq_linear_hz"].iloc[0]),
                     "opening_amplitude_linear_estimate_m": op["linear_estimate_m"],
                     "opening_amplitude_interpolated_m": op["interpolated_m"],
                     "largest_closed_amplitude_m": float(last["amplitude_m"]),
                     "rel_shift_at_largest_closed": float(last["rel_shift_vs_linear"]),
                     "pair_energy_fraction_weakest": float(d["pair_energy_fraction"].iloc[0]),
                     "pair_energy_fraction_at_largest_closed": float(last["pair_energy_fraction"]),
                     "strain_contact": int(d["strain_contact"].iloc[-1])})
    return pd.DataFrame(rows)


def wsl_covariance(table: pd.DataFrame, half_width_deg: float, labels: Sequence[str]) -> NDArray[np.float64]:
    """Covariance (Hz^2) of the linear WSL frequencies over the realisations at ``half_width_deg``,
    in the order of ``labels``: neighbouring WSLs share contacts, so their errors correlate."""
    lin = table[(table["method"] == "linear") & np.isclose(table["half_width_deg"], half_width_deg)]
    if lin.empty:
        raise ValueError(f"no linear angle-tolerance rows at half_width_deg = {half_width_deg!r}; "
                         "add it to sweeps.angle_tolerance.*.half_widths_deg")
    wide = lin.pivot_table(index=["seed", "sample"], columns="wsl", values="freq_hz")
    return np.cov(wide[list(labels)].to_numpy().T)
