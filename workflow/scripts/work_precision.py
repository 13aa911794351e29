"""Rule work_precision: error against run time of every integrator on the verification scene
(granular_wsl.studies.work_precision) -> results/benchmarks/work_precision.csv and its figure."""
from granular_wsl import plotting
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.provenance import provenance
from granular_wsl.pipeline.scene import verification_problem
from granular_wsl.studies.work_precision import WP_COLUMNS, default_tolerance, work_precision

log = script_logger(snakemake)
p = snakemake.params
wp = dict(p.wp)
problem = verification_problem(p.scene, read_csv(snakemake.input.chain), p.eccentricity)
rows = work_precision(
    problem, float(wp["duration_s"]), scipy_rtols=dict(wp["scipy_rtols"]), fast_rtols=list(wp["fast_rtols"]),
    symplectic_dts=dict(wp["symplectic_dt_s"]), reference_rtol=float(wp["reference_rtol"]),
    repeats=int(wp["repeats"]), target_error=float(wp["target_error"]),
    stiff_rtols=[float(r) for r in wp.get("stiff_rtols", [])],
    long_duration_s=None if wp.get("long_duration_s") is None else float(wp["long_duration_s"]), log=log.info)
write_csv(snakemake.output.table, {c: [r[c] for r in rows] for c in WP_COLUMNS})
peers = read_csv(snakemake.input.peers) if snakemake.input.peers else None
plotting.save(plotting.work_precision_figure(rows, peers), [snakemake.output.png, snakemake.output.pdf],
              provenance({"numerics": wp}), "Work-precision: error against run time")
log.info("default tolerance (loosest compiled rtol with error <= %g): %g", float(wp["target_error"]),
         default_tolerance(rows))
