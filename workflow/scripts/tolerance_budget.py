"""Rule tolerance_budget: per-contact angle tolerances meeting the scene's targets, the
first-order sigma against a Monte Carlo, a Monte Carlo check of the budget, and the figure."""
from granular_wsl import plotting
from granular_wsl.analysis.sensitivity import sensitivity_table, wsl_modes
from granular_wsl.analysis.wsl import WSLCriteria
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Material
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import chain_for_scene, excitation_shape
from granular_wsl.pipeline.settings import scene_chain_factory, tolerance_settings
from granular_wsl.studies.tolerance import Target, tolerance_study

log = script_logger(snakemake)
p, st = snakemake.params, snakemake.params.settings
sc, mc, bd = p.scene, st["monte_carlo"], st["budget"]
chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
mat, crit = Material.from_config(sc["material"]), WSLCriteria(**sc["wsl"])
modes = eigenmodes(chain)
exc = excitation_shape(sc, {w: modes.freq_hz[i] for w, i in wsl_modes(chain, modes, crit).items()})
table = sensitivity_table(chain, mat, p.eccentricity, crit, exc)
targets = [Target.from_config(q, t, bd["coverage"]) for q, t in st["targets"].items()]
res = tolerance_study(table, chain.angles_deg, targets, st["monte_carlo_quantities"], tolerance_settings(mc, bd),
                      scene_chain_factory(sc, chain.precompression_N, p.eccentricity), crit, exc)
for path, df in ((snakemake.output.budget, res.budget), (snakemake.output.mc, res.comparison),
                 (snakemake.output.check, res.check)):
    write_csv(path, df)
fig = plotting.tolerance_budget_figure(res.budget, res.comparison)
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(dict(st)), f"Angle tolerance budget, {sc['scene']}")
log.info("first order holds up to +-%.4g deg\nbudget:\n%s\ncheck:\n%s", res.linear_range_deg,
         res.budget[res.budget.quantity == "all"].to_string(), res.check.to_string())
