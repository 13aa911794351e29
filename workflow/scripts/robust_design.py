"""Rule robust_design: per family and angle resolution, the design of the search grid least
sensitive to angle errors (granular_wsl.studies.robust_design), its Monte Carlo against the
current fit's, the table and the figure."""
import pandas as pd

from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.plotting import save
from granular_wsl.plotting.robust_figures import robust_design_figure
from granular_wsl.studies.design import DesignSpec
from granular_wsl.studies.design_fit import apply_fit
from granular_wsl.studies.robust_design import (
    ChainSetup,
    Claim,
    RobustDesignSettings,
    robust_design_study,
)

log = script_logger(snakemake)
p, st = snakemake.params, snakemake.params.settings
claims = read_csv(snakemake.input.claims).set_index("design")
mat, bnd = Material.from_config(p.material), Boundary.from_config(p.boundary)
settings = RobustDesignSettings.from_config(st)
parts = []
for fam, path, fit in zip(st["families"], snakemake.input.searches, snakemake.input.fits):
    d = apply_fit(p.designs[fam], read_csv(fit), fam)  # the current fit: the template of every candidate
    base = DesignSpec.from_config(fam, {k: v for k, v in d.items() if k != "angle_resolution_deg"})
    setup = ChainSetup.from_search(d["search"], mat, float(p.precompression_N), bnd, p.damping_tau_s, p.eccentricity)
    claim = Claim.from_row(claims.loc[d["paper_claim"]], st["period_weight"])
    parts.append(robust_design_study(fam, read_csv(path), base, setup, claim, settings))
    log.info("%s:\n%s", fam, parts[-1].summary.drop(columns=["angles_deg"]).T.to_string())
summary = pd.concat([x.summary for x in parts], ignore_index=True)
write_csv(snakemake.output.table, summary)
write_csv(snakemake.output.objective, pd.concat([x.objective for x in parts], ignore_index=True))
fig = robust_design_figure(summary, pd.concat([x.samples for x in parts], ignore_index=True))
save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(dict(st)), "Robust Fig. 5 design")
