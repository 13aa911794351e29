"""Rule bloch_table: localisation range and BO period of every 'bloch' scene
(granular_wsl.bloch), beside the paper's Fig. 5 claims -> results/tables/bloch_oscillations.csv."""
import numpy as np
import pandas as pd

from granular_wsl.bloch import bo_row
from granular_wsl.design import band_edge_gradient, in_band_cells
from granular_wsl.excitation import with_amplitude
from granular_wsl.io import read_csv, read_simulation, write_csv
from granular_wsl.logs import script_logger
from granular_wsl.scene import chain_for_scene, excitation_shape

log = script_logger(snakemake)
p = snakemake.params
claims = read_csv(snakemake.input.claims).set_index("design")
rows = []
for sim_path, chain_path, (name, sc) in zip(snakemake.input.sims, snakemake.input.chains, p.scenes.items()):
    sim, attrs = read_simulation(sim_path)
    table = read_csv(chain_path)
    chain = chain_for_scene(sc, table)
    exc = with_amplitude(excitation_shape(sc), float(attrs["amplitude_m"]))
    design = p.designs.get(sc["chain"], {})
    claim = claims.loc[design["paper_claim"]] if design.get("paper_claim") in claims.index else None
    paper_range = None if claim is None else (int(claim.loc_first_particle), int(claim.loc_last_particle))
    b = sc["bloch"]
    row = {"scene": name, "design": sc["chain"], "f_c_hz": exc.f_center_hz,
           **bo_row(chain, exc, sim.t, sim.u, sim.v, sim.u0, float(b["fraction"]),
                    float(b["f_min_hz"]), float(b["f_max_hz"]), paper_range,
                    tuple(float(x) for x in b["other_fractions"]))}
    band = in_band_cells(chain, exc.f_center_hz)
    row["in_band_first_particle"] = float(2 * band.min()) if band.size else np.nan
    row["in_band_last_particle"] = float(2 * band.max()) if band.size else np.nan
    grad = band_edge_gradient(chain, int(row["loc_first_particle"]), int(row["loc_last_particle"]))
    row["f_b_gradient_hz_per_cell"] = grad
    row["bo_period_from_gradient_s"] = 1.0 / grad if grad > 0 else np.nan
    row["paper_loc_first"] = np.nan if claim is None else int(claim.loc_first_particle)
    row["paper_loc_last"] = np.nan if claim is None else int(claim.loc_last_particle)
    row["paper_bo_period_s"] = np.nan if claim is None else float(claim.bo_period_s)
    res = design.get("angle_resolution_deg")
    row["angle_resolution_deg"] = np.nan if res is None else float(res)
    row["graded_contacts"] = design.get("graded_contacts", "")
    row["min_angle_deg"] = float(np.min(table["angle_deg"]))
    row["model_contact"] = attrs.get("model_contact", "")
    row["max_transmitted_force_N"] = float(attrs.get("max_transmitted_force_N", np.nan))
    row["min_relative_compression"] = float(attrs.get("min_relative_compression", np.nan))
    rows.append(row)
    log.info("%s: range %d-%d, T_B %.4g +- %.2g s, eigen %.4g s", name, row["loc_first_particle"],
             row["loc_last_particle"], row["bo_period_s"], row["bo_period_uncertainty_s"],
             row["bo_period_eigen_s"])
write_csv(snakemake.output.table, pd.DataFrame(rows))
