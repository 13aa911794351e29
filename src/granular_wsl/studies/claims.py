"""The paper's quantitative claims (``data_ref/claims.csv``) beside what the pipeline recomputes,
each with a verdict: ``results/tables/claims.csv``. Paper values come in as tables; none is
written here."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd

from ..analysis.wsl import WSLCriteria
from ..analysis.wsl_tracking import wsl_reference
from ..physics import gravity
from ..physics.chain import Chain

CLAIM_COLUMNS = ("claim", "paper_value", "recomputed_value", "verdict", "units", "notes")


def verdict(paper: float, recomputed: float, rel_tol: float) -> str:
    """``confirmed (+x.xx %)`` when |recomputed/paper - 1| <= rel_tol, else ``not reproduced (r x the paper)``."""
    dev = recomputed / paper - 1.0
    if math.isfinite(paper) and abs(dev) <= rel_tol:
        return f"confirmed ({100 * dev:+.2f} %)"
    return f"not reproduced ({recomputed / paper:.2f}x the paper)"


@dataclass(frozen=True)
class PaperValues:
    """The paper's numbers the claims are checked against (data_ref/): ``claims``, the
    ``paper_value`` of claims.csv indexed by claim; ``parameters``, the ``value`` of
    model_parameters.csv indexed by parameter; ``wsl``, wsl_frequencies.csv (numerical and
    experimental WSL frequencies, Hz, and the reported relative errors, %)."""

    claims: pd.Series
    parameters: pd.Series
    wsl: pd.DataFrame


@dataclass(frozen=True)
class ClaimsSettings:
    """The numbers of the claim audit: the pipeline's damping time ``damping_tau_s`` (s, config
    ``damping_tau_s``), and from config ``claims`` the relative deviation below which a number is
    confirmed (``consistent_rel_tol``), g for the gravity audit (``gravity_m_per_s2``, m/s^2) and
    the frequency of Q = omega tau (``q_frequency_hz``, Hz); ``criteria``: the WSL criteria of the
    chain's eigenmode WSLs."""

    damping_tau_s: float
    consistent_rel_tol: float = 0.1
    gravity_m_per_s2: float = 9.80665
    q_frequency_hz: float = 20000.0
    criteria: WSLCriteria = WSLCriteria()

    @classmethod
    def from_config(cls, claims: Mapping[str, Any], damping_tau_s: float, wsl: Mapping[str, Any]) -> ClaimsSettings:
        """Config ``claims``, the pipeline's ``damping_tau_s`` and the chain's ``wsl`` criteria
        (numbers as float)."""
        return cls(damping_tau_s=float(damping_tau_s), consistent_rel_tol=float(claims["consistent_rel_tol"]),
                   gravity_m_per_s2=float(claims["gravity_m_per_s2"]), q_frequency_hz=float(claims["q_frequency_hz"]),
                   criteria=WSLCriteria(**wsl))


def claims_table(chain: Chain, paper: PaperValues, f_wall_N: np.ndarray, sim_attrs: Mapping[str, Any],
                 amplitude: pd.DataFrame, calibration: pd.DataFrame, settings: ClaimsSettings) -> pd.DataFrame:
    """One row per claim (columns :data:`CLAIM_COLUMNS`).

    ``paper``: the paper's values (:class:`PaperValues`); ``f_wall_N`` (N) and ``sim_attrs``: the
    claims scene's simulation; ``amplitude``: the amplitude sweep's summary indexed by WSL;
    ``calibration``: results/tables/calibration.csv; ``settings``: :class:`ClaimsSettings`."""
    claims, parameters, paper_wsl = paper.claims, paper.parameters, paper.wsl
    damping_tau_s = settings.damping_tau_s
    tol = settings.consistent_rel_tol
    rows: list[dict[str, Any]] = []

    def add(claim: str, paper: float, recomputed: float, unit: str, notes: str, v: str | None = None) -> None:
        rows.append({"claim": claim, "paper_value": paper, "recomputed_value": recomputed,
                     "verdict": verdict(paper, recomputed, tol) if v is None else v, "units": unit, "notes": notes})

    g = settings.gravity_m_per_s2
    audit = gravity.gravity_audit(chain, g)
    add("gravity_extra_static_force_bottom", claims["gravity_extra_static_force_bottom"],
        audit["extra_force_actuator"], "fraction of F0",
        f"N m g / F0 on the actuator spring, N = {chain.n_particles}, m g = "
        f"{audit['weight_per_particle_N']:.4f} N; lowest Hertz contact {audit['extra_force_bottom_contact']:.4f}")
    add("gravity_band_edge_variation", claims["gravity_band_edge_variation"], audit["band_edge_change_max"],
        "fraction", f"largest change of f_a, f_b, f_c over all cells (Eq. 6) = (F_1/F0)^(1/6) - 1 = "
        f"{audit['band_edge_scaling_prediction']:.5f}; the paper's value is "
        f"{claims['gravity_band_edge_variation'] / audit['band_edge_change_max']:.1f}x larger, so its conclusion "
        "(gravity negligible) holds with more margin")
    add("gravity_wsl_frequency_change", math.nan, audit["eigenfreq_change_max"], "fraction",
        "not stated in the paper: largest eigenfrequency change of Eq. (5) with gravity", v="new (no paper value)")

    fmax = float(np.max(np.abs(f_wall_N)))
    F0 = chain.precompression_N
    drive = (f"scene {sim_attrs.get('scene')}: drive {float(sim_attrs.get('amplitude_m', math.nan)) * 1e9:.3g} nm, "
             f"set so that the linearised chain transmits {sim_attrs.get('target_max_force_N', 'n/a')} N (so not "
             f"independent); {sim_attrs.get('model_contact')} contacts")
    add("max_transmitted_dynamic_force", claims["max_transmitted_dynamic_force"], fmax, "N",
        f"max |f_wall| of the nonlinear simulation; {drive}")
    add("max_transmitted_force_fraction_of_F0", claims["max_transmitted_force_fraction_of_F0"], fmax / F0,
        "fraction", drive)
    zmin = float(sim_attrs.get("min_relative_compression", math.nan))
    if "WSL1" in amplitude.index:
        op = float(amplitude.loc["WSL1", "opening_amplitude_interpolated_m"])
        note = (f"min (delta + du)/delta over the run = {zmin:.4f} (contacts closed); a GMSP at WSL1 first opens a "
                f"contact at {op * 1e9:.0f} nm, {op / float(sim_attrs.get('amplitude_m', math.nan)):.0f}x this drive")
    else:
        note = f"min (delta + du)/delta over the run = {zmin:.4f}"
    add("drive_is_weakly_nonlinear_max_contact_strain", math.nan, 1.0 - zmin, "1", note,
        v="confirmed (contacts never open)" if zmin > 0 else "rejected (a contact opens)")

    tau_printed = float(parameters["damping_tau_printed"])
    w = 2 * math.pi * settings.q_frequency_hz
    add("damping_tau_printed_quality_factor", tau_printed, w * tau_printed, "paper: s; recomputed: Q = omega tau (1)",
        f"Q at {settings.q_frequency_hz:g} Hz; Q ~ 1.6 would wash out every WSL peak and BO (docs/paper_notes.md 5); "
        f"the pipeline uses tau = {damping_tau_s:g} s, Q = {w * damping_tau_s:.0f}", v="misprint (12.5 ms meant)")

    ref = wsl_reference(chain, settings.criteria)
    num = paper_wsl[paper_wsl["source"] == "numerical"].set_index("label")["freq_hz"]
    expw = paper_wsl[paper_wsl["source"] == "experimental"].set_index("label")
    for i, lab in enumerate(ref.labels):
        if lab in num.index:
            add(f"numerical_{lab}_frequency", float(num[lab]), float(ref.freq_hz[i]), "Hz",
                f"linear eigenmode of Eq. (5), peak particles {ref.peak_particles[i]}")
        if lab in expw.index and lab in num.index:
            rel = 100 * (float(expw.loc[lab, "freq_hz"]) / float(num[lab]) - 1)
            add(f"experimental_{lab}_relative_error", float(expw.loc[lab, "rel_error_reported_pct"]), rel, "%",
                "(exp - num)/num from the paper's own frequencies")

    single = calibration[(calibration["data"] == "experiment") & (calibration["dof"] > 0)
                         & calibration["sigma_model"].str.startswith("angle cov")]
    for hyp, d in single.groupby("case", sort=False):
        r = d.iloc[0]
        add(f"single_cause_{hyp}_explains_upshifts", math.nan, float(r["p_value"]), "p-value of chi^2",
            f"fit {', '.join(f'{x.parameter} = {x.fitted:.4g} +- {x.std:.2g}' for x in d.itertuples())}; "
            f"chi2 = {r['chi2']:.2f}, dof = {int(r['dof'])}, sigma: {r['sigma_model']}", v=str(r["verdict"]))
    return pd.DataFrame(rows, columns=list(CLAIM_COLUMNS))
