"""Rule claims: results/tables/claims.csv, the paper's quantitative claims (data_ref/) beside
what this pipeline recomputes, with a verdict. Paper values are read, never written in code."""
import math

import numpy as np
import pandas as pd

from granular_wsl import gravity
from granular_wsl.chain import build_chain
from granular_wsl.io import read_csv, read_simulation, write_csv
from granular_wsl.logs import script_logger
from granular_wsl.params import Boundary, Material
from granular_wsl.sweeps import wsl_reference
from granular_wsl.wsl import WSLCriteria

log = script_logger(snakemake)
ph, cfg = snakemake.params.physics, snakemake.params.claims
tol = float(cfg["consistent_rel_tol"])
claims = read_csv(snakemake.input.claims).set_index("claim")["paper_value"]
pars = read_csv(snakemake.input.parameters).set_index("parameter")["value"]
paper_wsl = read_csv(snakemake.input.paper_wsl)
chain = build_chain(ph["chain"], ph["angles_deg"], Material.from_config(ph["material"]),
                    float(ph["precompression_N"]), Boundary.from_config(ph["boundary"]), ph["eccentricity"])
rows = []


def add(claim, paper, recomputed, unit, notes, verdict=None):
    if verdict is None:
        dev = recomputed / paper - 1.0
        ok = math.isfinite(paper) and abs(dev) <= tol
        verdict = f"confirmed ({100 * dev:+.2f} %)" if ok else f"not reproduced ({recomputed / paper:.2f}x the paper)"
    rows.append({"claim": claim, "paper_value": paper, "recomputed_value": recomputed, "verdict": verdict,
                 "units": unit, "notes": notes})


g = float(cfg["gravity_m_per_s2"])
audit = gravity.gravity_audit(chain, g)
add("gravity_extra_static_force_bottom", claims["gravity_extra_static_force_bottom"], audit["extra_force_actuator"],
    "fraction of F0", f"N m g / F0 on the actuator spring, N = {chain.n_particles}, m g = "
    f"{audit['weight_per_particle_N']:.4f} N; lowest Hertz contact {audit['extra_force_bottom_contact']:.4f}")
add("gravity_band_edge_variation", claims["gravity_band_edge_variation"], audit["band_edge_change_max"], "fraction",
    f"largest change of f_a, f_b, f_c over all cells (Eq. 6) = (F_1/F0)^(1/6) - 1 = "
    f"{audit['band_edge_scaling_prediction']:.5f}; the paper's value is "
    f"{claims['gravity_band_edge_variation'] / audit['band_edge_change_max']:.1f}x larger, so its conclusion "
    "(gravity negligible) holds with more margin")
add("gravity_wsl_frequency_change", math.nan, audit["eigenfreq_change_max"], "fraction",
    "not stated in the paper: largest eigenfrequency change of Eq. (5) with gravity", verdict="new (no paper value)")

sim, attrs = read_simulation(snakemake.input.sim)
fmax = float(np.max(np.abs(sim.f_wall)))
F0 = float(ph["precompression_N"])
drive = (f"scene {attrs.get('scene')}: drive {float(attrs.get('amplitude_m', math.nan)) * 1e9:.3g} nm, set so that "
         f"the linearised chain transmits {attrs.get('target_max_force_N', 'n/a')} N (so not independent); "
         f"{attrs.get('model_contact')} contacts")
add("max_transmitted_dynamic_force", claims["max_transmitted_dynamic_force"], fmax, "N",
    f"max |f_wall| of the nonlinear simulation; {drive}")
add("max_transmitted_force_fraction_of_F0", claims["max_transmitted_force_fraction_of_F0"], fmax / F0, "fraction", drive)
zmin = float(attrs.get("min_relative_compression", math.nan))
amp = read_csv(snakemake.input.amplitude).set_index("wsl")
if "WSL1" in amp.index:
    op = float(amp.loc["WSL1", "opening_amplitude_interpolated_m"])
    note = (f"min (delta + du)/delta over the run = {zmin:.4f} (contacts closed); a GMSP at WSL1 first opens a "
            f"contact at {op * 1e9:.0f} nm, {op / float(attrs.get('amplitude_m', math.nan)):.0f}x this drive")
else:
    note = f"min (delta + du)/delta over the run = {zmin:.4f}"
add("drive_is_weakly_nonlinear_max_contact_strain", math.nan, 1.0 - zmin, "1", note,
    verdict="confirmed (contacts never open)" if zmin > 0 else "rejected (a contact opens)")

tau_printed = float(pars["damping_tau_printed"])
w = 2 * math.pi * float(cfg["q_frequency_hz"])
add("damping_tau_printed_quality_factor", tau_printed, w * tau_printed, "paper: s; recomputed: Q = omega tau (1)",
    f"Q at {cfg['q_frequency_hz']:g} Hz; Q ~ 1.6 would wash out every WSL peak and BO (PAPER_NOTES 5); "
    f"the pipeline uses tau = {float(snakemake.params.damping_tau_s):g} s, Q = {w * float(snakemake.params.damping_tau_s):.0f}",
    verdict="misprint (12.5 ms meant)")

ref = wsl_reference(chain, WSLCriteria(**ph["wsl"]))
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

cal = read_csv(snakemake.input.calibration)
single = cal[(cal["data"] == "experiment") & (cal["dof"] > 0) & cal["sigma_model"].str.startswith("angle cov")]
for hyp, d in single.groupby("case", sort=False):
    r = d.iloc[0]
    add(f"single_cause_{hyp}_explains_upshifts", math.nan, float(r["p_value"]), "p-value of chi^2",
        f"fit {', '.join(f'{x.parameter} = {x.fitted:.4g} +- {x.std:.2g}' for x in d.itertuples())}; "
        f"chi2 = {r['chi2']:.2f}, dof = {int(r['dof'])}, sigma: {r['sigma_model']}",
        verdict=str(r["verdict"]))
table = pd.DataFrame(rows)
write_csv(snakemake.output.table, table)
log.info("\n%s", table[["claim", "paper_value", "recomputed_value", "verdict"]].to_string())
