"""Rule wsl_table: results/tables/wsl_peaks.csv, PSD and eigen WSLs of every scene, with their
uncertainty (PSD half-bin + solver error from the work-precision report) and the paper's values
beside them (data_ref/wsl_frequencies.csv, read only to compare)."""
from granular_wsl.analysis.wsl_table import assemble_wsl_table
from granular_wsl.pipeline.io import read_csv, write_csv
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
tables = [read_csv(p) for p in list(snakemake.input.psd) + list(snakemake.input.eigen)]
table = assemble_wsl_table(tables, read_csv(snakemake.input.paper), snakemake.params.paper_ref,
                           read_csv(snakemake.input.work_precision).to_dict("records"))
write_csv(snakemake.output.table, table)
log.info("\n%s", table.to_string())
