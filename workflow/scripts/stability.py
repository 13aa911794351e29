"""Rule stability: stiff and extreme cases of Eq. (4), one row per case (granular_wsl.numerics)."""
from granular_wsl import numerics
from granular_wsl.io import write_csv
from granular_wsl.logs import script_logger

log = script_logger(snakemake)
s = dict(snakemake.params.stability)
rows = numerics.stability_suite(
    duration_s=float(s["duration_s"]), undamped_duration_s=float(s["undamped_duration_s"]),
    undamped_sweep_s=float(s["undamped_sweep_s"]), rtol=float(s["rtol"]), reference_rtol=float(s["reference_rtol"]),
    error_limit=float(s["error_limit"]), psd_limit=float(s["psd_limit"]), drift_limit=float(s["drift_limit"]),
    stiff_duration_s=float(s["stiff_duration_s"]), stiff_reference_rtol=float(s["stiff_reference_rtol"]),
    stiff_error_limit=float(s["stiff_error_limit"]), log=log.info)
write_csv(snakemake.output.table, {c: [r[c] for r in rows] for c in numerics.STABILITY_COLUMNS})
for r in rows:
    log.info("%-24s %-5s %s", r["case"], "PASS" if r["passed"] else "FAIL", r["criterion"])
