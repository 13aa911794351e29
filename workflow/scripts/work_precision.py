"""Rule work_precision: error against run time of every integrator (granular_wsl.numerics)."""
from granular_wsl import numerics
from granular_wsl.io import write_csv
from granular_wsl.logs import script_logger
from granular_wsl.params import Boundary, Material
from granular_wsl.provenance import provenance

log = script_logger(snakemake)
p = snakemake.params
wp = dict(p.wp)
chain, exc, model = numerics.paper_problem(
    float(wp["duration_s"]), precompression_N=float(p.precompression_N), damping_tau_s=float(p.damping_tau_s),
    material=Material.from_config(p.material), boundary=Boundary.from_config(p.boundary), angles_deg=p.angles_deg)
rows = numerics.work_precision(
    chain, exc, model, float(wp["duration_s"]), scipy_rtols=dict(wp["scipy_rtols"]), fast_rtols=list(wp["fast_rtols"]),
    symplectic_dts=dict(wp["symplectic_dt_s"]), reference_rtol=float(wp["reference_rtol"]),
    repeats=int(wp["repeats"]), target_error=float(wp["target_error"]),
    stiff_rtols=[float(r) for r in wp.get("stiff_rtols", [])],
    long_duration_s=None if wp.get("long_duration_s") is None else float(wp["long_duration_s"]), log=log.info)
write_csv(snakemake.output.table, {c: [r[c] for r in rows] for c in numerics.WP_COLUMNS})
fig = numerics.work_precision_figure(rows)
numerics.save_figure(fig, [snakemake.output.png, snakemake.output.pdf], provenance({"numerics": wp}),
                     "Work-precision: error against run time")
log.info("default tolerance (loosest compiled rtol with error <= %g): %g", float(wp["target_error"]),
         numerics.default_tolerance(rows))
