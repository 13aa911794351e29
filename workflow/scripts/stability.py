"""Rule stability: stiff and extreme variants of the verification scene, one row per case
(granular_wsl.studies.stability) -> results/tables/stability.csv; fails when a case fails its
criterion (studies.stability.failed_cases), the rows being in the log."""
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger
from granular_wsl.pipeline.scene import verification_problem
from granular_wsl.studies.stability import (
    STABILITY_COLUMNS,
    StabilitySettings,
    failed_cases,
    stability_suite,
)

log = script_logger(snakemake)
p = snakemake.params
problem = verification_problem(p.scene, read_csv(snakemake.input.chain), p.eccentricity)
rows = stability_suite(problem, StabilitySettings.from_config(p.stability), log=log.info)
for r in rows:
    log.info("%-24s %-5s %s", r["case"], "PASS" if r["passed"] else "FAIL", r["criterion"])
failed = failed_cases(rows)
if failed:
    for f in failed:
        log.error(f)
    raise SystemExit("granular-wsl: " + "\n".join(failed))
write_csv(snakemake.output.table, {c: [r[c] for r in rows] for c in STABILITY_COLUMNS})
