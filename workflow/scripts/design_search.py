"""Rule design_search: grid of design parameters -> localisation range and BO period of each
(linearised chain, granular_wsl.design.evaluate_design), with the mismatch to the paper's claim."""
import functools

import numpy as np
import pandas as pd

from granular_wsl.physics.excitation import GaussianPulse
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.studies.design import DesignSpec, claim_mismatch, evaluate_design, grid_search, search_axes

log = script_logger(snakemake)
p = snakemake.params
name = snakemake.wildcards.chain
cfg = p.design
s = cfg["search"]
base = DesignSpec.from_config(name, {k: v for k, v in cfg.items() if k != "angle_resolution_deg"})
exc = GaussianPulse(amplitude_m=1.0, f_center_hz=float(s["f_center_hz"]), fwhm_s=float(s["fwhm_s"]))
evaluate = functools.partial(
    evaluate_design, material=Material.from_config(p.material), precompression_N=float(p.precompression_N),
    boundary=Boundary.from_config(p.boundary), exc=exc, damping_tau_s=float(p.damping_tau_s),
    duration_s=float(s["duration_s"]), model=p.eccentricity, dt_s=float(s["dt_s"]),
    fraction=float(s["fraction"]))
rows = pd.DataFrame(grid_search(base, search_axes(s, base.profile), evaluate))
claims = read_csv(snakemake.input.claims).set_index("design")
if cfg.get("paper_claim") in claims.index:
    c = claims.loc[cfg["paper_claim"]]
    ok = rows["feasible"] == 1
    rows["mismatch"] = np.nan
    rows.loc[ok, "mismatch"] = [claim_mismatch(r, int(c.loc_first_particle), int(c.loc_last_particle),
                                               float(c.bo_period_s)) for _, r in rows[ok].iterrows()]
    best = rows.loc[rows["mismatch"].idxmin()]
    log.info("%s: best of %d designs: %s", name, len(rows), best.to_dict())
if "soft_angle_deg" not in rows:
    rows["soft_angle_deg"] = base.soft_angle_deg
rows.insert(0, "design", name)
rows.insert(1, "profile", base.profile)
rows["f_center_hz"] = exc.f_center_hz
write_csv(snakemake.output.table, rows)
log.info("%s: %d designs, %d feasible", name, len(rows), int(rows["feasible"].sum()))
