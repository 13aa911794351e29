"""Rule tolerance_budget: per-contact angle tolerances meeting the scene's targets, the
first-order sigma against a Monte Carlo, a Monte Carlo check of the budget, and the figure."""
from granular_wsl import plotting, study_figures
from granular_wsl.analysis.sensitivity import sensitivity_table, wsl_modes
from granular_wsl.io import read_csv, write_csv
from granular_wsl.linear import eigenmodes
from granular_wsl.logs import script_logger
from granular_wsl.params import Boundary, Material
from granular_wsl.provenance import provenance
from granular_wsl.scene import chain_for_scene, excitation_shape
from granular_wsl.studies.tolerance import Target, budget_check, first_order_vs_mc, tolerance_budget
from granular_wsl.wsl import WSLCriteria

log = script_logger(snakemake)
p, st = snakemake.params, snakemake.params.settings
sc, mc, bd = p.scene, st["monte_carlo"], st["budget"]
chain = chain_for_scene(sc, read_csv(snakemake.input.chain))
mat, bnd, crit = Material.from_config(sc["material"]), Boundary.from_config(sc["boundary"]), WSLCriteria(**sc["wsl"])
modes = eigenmodes(chain)
exc = excitation_shape(sc, {w: modes.freq_hz[i] for w, i in wsl_modes(chain, modes, crit).items()})
table = sensitivity_table(chain, mat, p.eccentricity, crit, exc)
targets = [Target.from_config(q, t, bd["coverage"]) for q, t in st["targets"].items()]
physics = dict(material=mat, precompression_N=chain.precompression_N, boundary=bnd, model=p.eccentricity,
               criteria=crit, bo_excitation=exc)
quantities = list(dict.fromkeys([t.quantity for t in targets] + list(st["monte_carlo_quantities"])))
cmp = first_order_vs_mc(table, chain.angles_deg, quantities=quantities, sigmas_deg=mc["sigmas_deg"],
                        n_samples=mc["samples"], seed=mc["seed"], agree_rel=mc["agree_rel"], **physics)
budget = tolerance_budget(table, chain.angles_deg, targets, bd["max_tolerance_deg"], bd["allocation"])
check = budget_check(budget, targets, chain.angles_deg, n_samples=bd["check_samples"], seed=bd["seed"], **physics)
for path, df in ((snakemake.output.budget, budget), (snakemake.output.mc, cmp), (snakemake.output.check, check)):
    write_csv(path, df)
fig = study_figures.tolerance_budget_figure(budget, cmp, float(bd["max_tolerance_deg"]))
plotting.save(fig, [snakemake.output.png, snakemake.output.pdf], provenance(dict(st)), f"Angle tolerance budget, {sc['scene']}")
log.info("budget (all targets):\n%s\ncheck:\n%s\nfirst order vs MC:\n%s", budget[budget.quantity == "all"].to_string(),
         check.to_string(), cmp.to_string())
