"""Synthetic laser Doppler vibrometry (LDV) of the chain, paper Sec. II, measurement model.

What the paper measures (Sec. II): the LDV beam passes through a hole in each enclosure at 45 deg
from the vertical (the chain axis) and records "a component of particle velocity"; particles are
measured one at a time, each acquisition synchronised to the actuation signal, and the records are
stacked into spectra (Fig. 3b) and space-time maps (Fig. 4b, d).

What the model implies: the discrete element model (Eq. 4) has one degree of freedom per particle,
the axial displacement u_j. The transverse velocity is identically zero in this model, so the beam
sees only the projection of the axial velocity,

    v_beam,j(t) = v_j(t) cos(theta),      theta = beam angle from the chain axis (45 deg),

and the axial velocity is reconstructed as v_j = v_beam,j / cos(theta). (In the real set-up any
transverse or rocking motion would add to v_beam and cannot be separated with one beam; the
model cannot produce it, so the synthetic experiment cannot either.)

Each acquisition ``j`` draws from its own generator ``numpy.random.default_rng([seed, j])``, so a
particle's record does not depend on how many or which other particles are measured. The draw
order within one acquisition is fixed: first the trigger delay (if jitter is on), then the noise.

Noise model: additive white Gaussian noise on v_beam, independent between samples and
acquisitions. ``noise_mode="floor"``: standard deviation ``noise_floor_m_per_s`` per sample (its
one-sided PSD level is 2 sigma^2 / f_s, see :func:`noise_psd_level`). ``noise_mode="snr"``:
sigma^2 = P_signal / 10^(snr_db/10), with P_signal the mean square of v_beam over *all* particles
and samples of the record, i.e. one noise floor for the whole chain, as with a real vibrometer
(an SNR per particle would hide the quiet far end of the chain in the same relative noise).

The recordings' file format lives in ``pipeline.recordings``; this module holds the
measurement model only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Literal, Mapping, Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import NDArray

from ..analysis.spacetime import spacetime_map
from ..analysis.spectra import PSD, psd_along_chain
from ..analysis.wsl import WSLCriteria, WSLPeak, pick_wsl_from_psd
from ..physics.chain import Chain, local_band_edges
from .peak_matching import (  # noqa: F401  (the comparison of the experiment with the simulation, re-exported)
    PAPER_COLUMNS,
    comparison_table,
    match_peaks,
    paper_reference,
    peaks_from_table,
    peaks_recovered,
)

NoiseMode = Literal["none", "floor", "snr"]
VELOCITY_UNITS: dict[str, float] = {"m/s": 1.0, "mm/s": 1e-3, "um/s": 1e-6}


@dataclass(frozen=True)
class LDVSettings:
    """The vibrometer and the acquisition protocol (config section ``experiment``)."""

    beam_angle_deg: float = 45.0  # angle between beam and chain axis (paper Sec. II)
    sampling_rate_hz: float = 1.0e6
    record_length_s: float | None = None  # None: the whole simulated record (less 6 jitter sigmas)
    noise_mode: NoiseMode = "floor"
    noise_floor_m_per_s: float = 0.0  # rms per sample on v_beam (noise_mode="floor")
    snr_db: float = 40.0  # chain-wide signal-to-noise ratio (noise_mode="snr")
    trigger_jitter_s: float = 0.0  # std of the Gaussian trigger delay of each acquisition
    seed: int = 0
    anti_alias: bool = True  # zero-phase low-pass at 0.45 f_s before resampling to a lower rate

    def __post_init__(self) -> None:
        if not (math.isfinite(self.beam_angle_deg) and 0.0 <= self.beam_angle_deg < 90.0):
            raise ValueError(f"experiment.beam_angle_deg must lie in [0, 90) degrees (at 90 the beam "
                             f"is normal to the axis and sees no axial velocity), got {self.beam_angle_deg!r}")
        if not (math.isfinite(self.sampling_rate_hz) and self.sampling_rate_hz > 0):
            raise ValueError(f"experiment.sampling_rate_hz must be positive, got {self.sampling_rate_hz!r}")
        if self.record_length_s is not None and not (math.isfinite(self.record_length_s) and self.record_length_s > 0):
            raise ValueError(f"experiment.record_length_s must be positive or null, got {self.record_length_s!r}")
        if self.noise_mode not in ("none", "floor", "snr"):
            raise ValueError(f"experiment.noise_mode must be 'none', 'floor' or 'snr', got {self.noise_mode!r}")
        if not (math.isfinite(self.noise_floor_m_per_s) and self.noise_floor_m_per_s >= 0):
            raise ValueError(f"experiment.noise_floor_m_per_s must be >= 0, got {self.noise_floor_m_per_s!r}")
        if not math.isfinite(self.snr_db):
            raise ValueError(f"experiment.snr_db must be finite (use noise_mode: none for no noise), got {self.snr_db!r}")
        if not (math.isfinite(self.trigger_jitter_s) and self.trigger_jitter_s >= 0):
            raise ValueError(f"experiment.trigger_jitter_s must be >= 0, got {self.trigger_jitter_s!r}")

    @property
    def cos_beam(self) -> float:
        return math.cos(math.radians(self.beam_angle_deg))


@dataclass(frozen=True)
class Recording:
    """One LDV acquisition of one particle: v_beam sampled at t_s (s after the trigger)."""

    particle: int  # 1-based, from the actuator side
    t_s: NDArray[np.float64]
    v_beam_m_per_s: NDArray[np.float64]
    beam_angle_deg: float
    sampling_rate_hz: float
    trigger_delay_s: float = float("nan")  # true delay (synthetic); unknown (nan) for real data
    source: str = "synthetic"


def beam_projection(v_axial: NDArray[np.float64], beam_angle_deg: float) -> NDArray[np.float64]:
    """v_beam = v_axial cos(theta): the only component the 1D model (Eq. 4) has (module docstring)."""
    return np.asarray(v_axial, float) * math.cos(math.radians(beam_angle_deg))


def axial_velocity(rec: Recording) -> NDArray[np.float64]:
    """Reconstructed axial velocity v = v_beam / cos(theta) (transverse motion assumed zero)."""
    c = math.cos(math.radians(rec.beam_angle_deg))
    if not (0.0 <= rec.beam_angle_deg < 90.0) or c < 1e-6:
        raise ValueError(f"recording of particle {rec.particle}: beam_angle_deg = {rec.beam_angle_deg!r} "
                         "leaves no axial component to reconstruct; it must lie in [0, 90)")
    return rec.v_beam_m_per_s / c


def noise_sigma(v_beam_all: NDArray[np.float64], settings: LDVSettings) -> float:
    """Per-sample noise standard deviation (m/s on the beam) for these settings.

    ``v_beam_all`` are the noise-free beam velocities of every acquisition (used by ``snr`` only).
    """
    if settings.noise_mode == "none":
        return 0.0
    if settings.noise_mode == "floor":
        return float(settings.noise_floor_m_per_s)
    p_signal = float(np.mean(np.square(v_beam_all)))
    return math.sqrt(p_signal / 10.0 ** (settings.snr_db / 10.0))


def noise_psd_level(sigma_m_per_s: float, sampling_rate_hz: float, beam_angle_deg: float = 45.0) -> float:
    """One-sided PSD level of the white noise after reconstruction, 2 (sigma/cos theta)^2 / f_s,
    in (m/s)^2/Hz: the floor it adds to every particle's PSD of the axial velocity."""
    c = math.cos(math.radians(beam_angle_deg))
    return 2.0 * (sigma_m_per_s / c) ** 2 / sampling_rate_hz


def _sample(t_sim: NDArray[np.float64], v: NDArray[np.float64], t_query: NDArray[np.float64],
            spline: Any = None) -> NDArray[np.float64]:
    """v(t_query) from the uniform simulated record: exact samples where t_query hits the grid, cubic
    spline otherwise (``spline``, if built already); zero before t = 0 (the chain rests before the actuation)."""
    dt = float(t_sim[1] - t_sim[0])
    idx = (t_query - t_sim[0]) / dt
    if t_query.size and t_query.max() > t_sim[-1] + 1e-9 * dt:
        raise ValueError(f"the LDV record reaches t = {t_query.max():.6g} s beyond the simulated "
                         f"{t_sim[-1]:.6g} s; shorten experiment.record_length_s or the jitter, "
                         "or simulate longer")
    near = np.rint(idx)
    if np.all(np.abs(idx - near) < 1e-6) and near.min() >= 0:
        return v[near.astype(int)]
    spline = spline if spline is not None else scipy.interpolate.CubicSpline(t_sim, v, axis=0, extrapolate=False)
    out = spline(np.clip(t_query, t_sim[0], t_sim[-1]))
    out[t_query < t_sim[0]] = 0.0
    return out


class _Source:
    """A simulated record as the vibrometer resamples it at one rate: anti-alias filtered once, one
    cubic spline per particle built on first use (``noise_sweep`` measures one record many times)."""

    def __init__(self, t_sim: NDArray[np.float64], v_sim: NDArray[np.float64], settings: LDVSettings) -> None:
        fs, fs_sim = settings.sampling_rate_hz, 1.0 / float(t_sim[1] - t_sim[0])
        self.t_sim, self.v, self.splines = t_sim, v_sim, {}
        if settings.anti_alias and fs < fs_sim * (1 - 1e-9):
            self.v = scipy.signal.sosfiltfilt(scipy.signal.butter(8, 0.45 * fs, fs=fs_sim, output="sos"), v_sim, axis=0)

    def sample(self, particle: int, t_query: NDArray[np.float64]) -> NDArray[np.float64]:
        v = self.v[:, particle - 1]
        if particle not in self.splines:
            self.splines[particle] = scipy.interpolate.CubicSpline(self.t_sim, v, axis=0, extrapolate=False)
        return _sample(self.t_sim, v, t_query, self.splines[particle])


def acquire_chain(t_sim: NDArray[np.float64], v_sim: NDArray[np.float64], settings: LDVSettings,
                  particles: Sequence[int] | None = None) -> list[Recording]:
    """Measure each particle of a simulated record (t_sim (n_t,), v_sim (n_t, N)) one at a time.

    Per acquisition j: trigger delay d_j ~ N(0, trigger_jitter_s) (the record at t_k holds the
    motion at t_k + d_j, i.e. the trigger fired d_j late), the beam projection of Eq. (4)'s axial
    velocity, resampling to ``sampling_rate_hz`` (zero-phase anti-alias filter if lower than the
    simulation's rate), and white noise of :func:`noise_sigma`.
    """
    t_sim = np.asarray(t_sim, float)
    v_sim = np.asarray(v_sim, float)
    if v_sim.ndim != 2 or v_sim.shape[0] != t_sim.size:
        raise ValueError(f"v_sim must be (n_t, N) with n_t = len(t_sim) = {t_sim.size}, got {v_sim.shape}")
    return _acquire(_Source(t_sim, v_sim, settings), settings, particles)


def _acquire(src: _Source, settings: LDVSettings, particles: Sequence[int] | None) -> list[Recording]:
    """``acquire_chain`` of the record of ``src``, made with the sampling rate and anti_alias of ``settings``."""
    t_sim = src.t_sim
    n = src.v.shape[1]
    parts = list(range(1, n + 1)) if particles is None else [int(p) for p in particles]
    for p in parts:
        if not 1 <= p <= n:
            raise ValueError(f"particle {p} is not in the chain (1..{n})")
    fs = settings.sampling_rate_hz
    # default: the whole simulated record, less 6 jitter standard deviations at the end so that a
    # late trigger never reaches past the simulation
    length = (settings.record_length_s if settings.record_length_s is not None
              else float(t_sim[-1] - t_sim[0]) - 6.0 * settings.trigger_jitter_s)
    n_rec = int(math.floor(length * fs + 1e-9)) + 1
    t_rec = np.arange(n_rec) / fs
    beams: list[NDArray[np.float64]] = []
    delays: list[float] = []
    rngs = {p: np.random.default_rng([int(settings.seed), p]) for p in parts}
    for p in parts:
        d = float(rngs[p].normal(0.0, settings.trigger_jitter_s)) if settings.trigger_jitter_s > 0 else 0.0
        delays.append(d)
        beams.append(beam_projection(src.sample(p, t_rec + d), settings.beam_angle_deg))
    sigma = noise_sigma(np.concatenate(beams), settings)
    out = []
    for p, d, vb in zip(parts, delays, beams):
        if sigma > 0:
            vb = vb + rngs[p].normal(0.0, sigma, size=vb.size)
        out.append(Recording(particle=p, t_s=t_rec.copy(), v_beam_m_per_s=vb,
                             beam_angle_deg=settings.beam_angle_deg, sampling_rate_hz=fs,
                             trigger_delay_s=d, source="synthetic"))
    return out


def assemble(recordings: Sequence[Recording], n_particles: int | None = None
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t (n_t,), v (n_t, N)): the reconstructed axial velocities stacked by particle 1..N.

    The records must cover particles 1..N once each (N = ``n_particles`` if given, e.g. the
    chain's) and share one sampling rate, one length and one time axis (to 1e-3 of a sample):
    records are stacked sample by sample, never cut or shifted. Input for
    ``spectra.psd_along_chain`` (the simulation's own function).
    """
    if not recordings:
        raise ValueError("no LDV recordings to assemble")
    if n_particles is not None and len(recordings) != n_particles:
        raise ValueError(f"{len(recordings)} LDV recordings for a chain of {n_particles} particles; "
                         "the manifest must list one recording per particle 1..N")
    recs = sorted(recordings, key=lambda r: r.particle)
    got = [r.particle for r in recs]
    want = list(range(1, len(recs) + 1))
    if got != want:
        missing = sorted(set(range(1, max(got) + 1)) - set(got))
        raise ValueError(f"recordings must cover particles 1..N once each; got {got} "
                         f"(missing {missing}, duplicates {sorted({p for p in got if got.count(p) > 1})})")
    fs = {r.sampling_rate_hz for r in recs}
    if max(fs) - min(fs) > 1e-9 * max(fs):
        raise ValueError(f"recordings have different sampling rates {sorted(fs)} Hz; resample them first")
    t = recs[0].t_s
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    for r in recs[1:]:
        if r.t_s.size != t.size:
            raise ValueError(f"recording of particle {r.particle} has {r.t_s.size} samples, particle "
                             f"{recs[0].particle} has {t.size}; every record must cover the same time "
                             "window (they are not cut to the shortest). Fix: record the same window.")
        if np.max(np.abs(r.t_s - t)) > 1e-3 * abs(dt):
            raise ValueError(f"recording of particle {r.particle} starts at t = {float(r.t_s[0]):.10g} s, particle "
                             f"{recs[0].particle} at {float(t[0]):.10g} s: the records do not share one time axis. "
                             "Fix: give every record's time relative to the same trigger.")
    v = np.column_stack([axial_velocity(r) for r in recs])
    return t, v


@dataclass(frozen=True)
class ExperimentAnalysis:
    """What rule ``experiment`` writes: the stacked axial velocities, their PSD along the chain,
    the WSL peaks picked from it and the space-time map."""

    t: NDArray[np.float64]
    v: NDArray[np.float64]
    trigger_delay_s: NDArray[np.float64]
    psd: PSD
    peaks: list[WSLPeak]
    spacetime: dict[str, NDArray[np.float64]]


def analyse_recordings(recordings: Sequence[Recording], chain: Chain, psd_settings: Mapping[str, Any],
                       wsl_settings: Mapping[str, Any], block_s: float) -> ExperimentAnalysis:
    """Recordings (synthetic or real) of every particle of ``chain`` -> axial velocity (assemble),
    the simulation's own PSD (``psd_along_chain`` with the scene's ``psd`` settings), WSL peak
    picking against the chain's local band edges (scene's ``wsl`` criteria) and the space-time
    map over blocks of ``block_s`` seconds.

    Refuses, naming the key and the fix, a PSD window that starts after the record ends."""
    t, v = assemble(recordings, chain.n_particles)
    t_start = float(psd_settings["t_start_s"])
    if not t_start < t[-1]:
        raise ValueError(f"psd.t_start_s = {t_start!r} s is not before the end of the recordings "
                         f"(t = {float(t[-1]):.10g} s). Fix: lower psd.t_start_s below {float(t[-1]):.10g} s.")
    psd = psd_along_chain(t, v, window=psd_settings["window"], nperseg=psd_settings["nperseg"],
                          t_start_s=t_start, f_max_hz=float(psd_settings["f_max_hz"]))
    peaks = pick_wsl_from_psd(psd, local_band_edges(chain), WSLCriteria(**wsl_settings))
    fs = float(recordings[0].sampling_rate_hz)
    st = spacetime_map(t, v, max(1, int(round(float(block_s) * fs))))
    delays = np.array([r.trigger_delay_s for r in sorted(recordings, key=lambda r: r.particle)], float)
    return ExperimentAnalysis(t=t, v=v, trigger_delay_s=delays, psd=psd, peaks=list(peaks), spacetime=st)


def psd_mode_shape(psd: PSD, freq_hz: float) -> NDArray[np.float64]:
    """|amplitude| profile along the chain at ``freq_hz``: sqrt(PSD_j) at the nearest bin,
    normalised to a maximum of 1 (the paper's Figs. 3c-d)."""
    i = int(np.argmin(np.abs(psd.freq_hz - freq_hz)))
    amp = np.sqrt(np.maximum(psd.psd[:, i], 0.0))
    top = amp.max()
    return amp / top if top > 0 else amp


def settings_from_config(cfg: Mapping[str, Any], **overrides: Any) -> LDVSettings:
    """LDVSettings from the validated config section ``experiment`` (extra keys ignored)."""
    keys = ("beam_angle_deg", "sampling_rate_hz", "record_length_s", "noise_mode", "noise_floor_m_per_s",
            "snr_db", "trigger_jitter_s", "seed", "anti_alias")
    kw = {k: cfg[k] for k in keys if k in cfg}
    kw.update(overrides)
    for k in ("beam_angle_deg", "sampling_rate_hz", "noise_floor_m_per_s", "snr_db", "trigger_jitter_s"):
        if k in kw:
            kw[k] = float(kw[k])
    return LDVSettings(**kw)


@dataclass(frozen=True)
class NoiseSweepSettings:
    """The numbers of the noise sweep (config ``experiment.noise_sweep``): the SNR levels
    (``snr_db``, dB, chain-wide; best to worst), the noise draws per level (``seeds``: seeds
    seed, seed+1, ... of the base settings), the frequency tolerance of a recovered WSL in PSD
    bins (``freq_tol_bins``) and the largest relative distance of a matched peak
    (``max_rel_distance``, as in :func:`peaks_recovered`)."""

    snr_db: tuple[float, ...]
    seeds: int
    freq_tol_bins: float = 1.0
    max_rel_distance: float = 0.15

    @classmethod
    def from_config(cls, sweep: Mapping[str, Any]) -> NoiseSweepSettings:
        """Config ``experiment.noise_sweep`` (but its ``scene``); the peak-matching distance keeps the
        study's default."""
        return cls(snr_db=tuple(sweep["snr_db"]), seeds=int(sweep["seeds"]), freq_tol_bins=float(sweep["freq_tol_bins"]))


def noise_sweep(t_sim: NDArray[np.float64], v_sim: NDArray[np.float64], base: LDVSettings,
                sweep: NoiseSweepSettings, sim_peaks: Sequence[WSLPeak],
                band_edges: Mapping[str, NDArray[np.float64]], criteria: WSLCriteria,
                psd_kwargs: Mapping[str, Any]) -> pd.DataFrame:
    """Measure the same simulation (``t_sim`` (s), ``v_sim`` (m/s, samples x particles)) with
    ``base`` at each SNR of ``sweep`` with ``sweep.seeds`` noise draws and run the simulation's
    own PSD (``spectra.psd_along_chain`` with ``psd_kwargs``) and peak picking
    (``wsl.pick_wsl_from_psd`` against ``band_edges`` and ``criteria``) on each; one row per
    (snr_db, seed) with :func:`peaks_recovered` (against ``sim_peaks``) and the per-label errors."""
    snr_db, n_seeds = sweep.snr_db, sweep.seeds
    freq_tol_bins, max_rel_distance = sweep.freq_tol_bins, sweep.max_rel_distance
    rows = []
    src = _Source(np.asarray(t_sim, float), np.asarray(v_sim, float), base)  # every draw resamples this record
    beams_all = np.concatenate([beam_projection(v_sim[:, j], base.beam_angle_deg) for j in range(v_sim.shape[1])])
    for snr in snr_db:
        for k in range(n_seeds):
            s = replace(base, noise_mode="snr", snr_db=float(snr), seed=int(base.seed) + k)
            t, v = assemble(_acquire(src, s, None))
            psd = psd_along_chain(t, v, **psd_kwargs)
            exp = pick_wsl_from_psd(psd, band_edges, criteria)
            ok = peaks_recovered(sim_peaks, exp, freq_tol_bins * psd.resolution_hz, max_rel_distance)
            row: dict[str, Any] = {"snr_db": float(snr), "seed": s.seed, "noise_rms_m_per_s": noise_sigma(beams_all, s),
                                   "resolution_hz": psd.resolution_hz, **ok}
            for sp, ep in match_peaks(sim_peaks, exp, max_rel_distance):
                row[f"{sp.label}_freq_error_hz"] = (ep.freq_hz - sp.freq_hz) if ep else np.nan
                row[f"{sp.label}_particles"] = ";".join(map(str, ep.peak_particles)) if ep else ""
            rows.append(row)
    return pd.DataFrame(rows)


def sweep_summary(sweep: pd.DataFrame) -> pd.DataFrame:
    """Per SNR level: success rate over seeds, mean number of WSLs found, share of draws whose
    localisation particles match, worst frequency error; ``first_failure`` marks the highest SNR
    at which some draw failed (where peak picking starts to fail)."""
    g = sweep.groupby("snr_db", sort=False)
    out = pd.DataFrame({"n_seeds": g["success"].size(), "success_rate": g["success"].mean(),
                        "n_exp_mean": g["n_exp"].mean(), "n_matched_mean": g["n_matched"].mean(),
                        "particles_match_rate": g["particles_match"].mean(),
                        "max_freq_error_hz": g["max_freq_error_hz"].max(),
                        "noise_rms_m_per_s": g["noise_rms_m_per_s"].mean()}).reset_index()
    out = out.sort_values("snr_db", ascending=False, kind="stable").reset_index(drop=True)
    failed = out.index[out["success_rate"] < 1.0]
    out["first_failure"] = False
    if len(failed):
        out.loc[failed[0], "first_failure"] = True
    return out


# --------------------------------------------------------------------------------------------
