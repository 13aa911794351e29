"""Rule work_precision: error against run time of every integrator on the verification scene
(granular_wsl.studies.work_precision) -> results/benchmarks/work_precision.csv and its figure; fails
when the scene's own tolerance misses the target error (studies.work_precision.scene_tolerance_problem)."""
from granular_wsl import plotting
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import verification_problem
from granular_wsl.studies import work_precision as wpr
from granular_wsl.studies.work_precision import WorkPrecisionSettings

log = script_logger(snakemake)
p = snakemake.params
wp, sc = dict(p.wp), p.scene
scene_solver = (str(sc["solver"]["method"]), float(sc["solver"]["rtol"]))
settings = WorkPrecisionSettings.from_config(wp)
rows = wpr.work_precision(verification_problem(sc, read_csv(snakemake.input.chain), p.eccentricity), settings,
                          scene_solver, log=log.info)
problem = wpr.scene_tolerance_problem(rows, sc["scene"], *scene_solver, settings.target_error)
if problem:  # the rows are in the log above; no table that would pass for a verdict
    log.error(problem)
    raise SystemExit(f"granular-wsl: {problem}")
write_csv(snakemake.output.table, {c: [r[c] for r in rows] for c in wpr.WP_COLUMNS})
peers = read_csv(snakemake.input.peers) if snakemake.input.peers else None
plotting.save(plotting.work_precision_figure(rows, peers, sc["scene"]), [snakemake.output.png, snakemake.output.pdf],
              provenance({"numerics": wp}), "Work-precision: error against run time")
log.info("loosest compiled rtol with error <= %g: %g; scene %s runs %s at %g", settings.target_error,
         wpr.default_tolerance(rows), sc["scene"], *scene_solver)
