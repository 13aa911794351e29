"""Rules bloch_table and model_error_table: the rows of the per-scene tables one after another,
as written (granular_wsl.pipeline.io.gather_csv), in one table."""
from granular_wsl.pipeline.io import gather_csv, write_csv
from granular_wsl.pipeline.logs import script_logger

log = script_logger(snakemake)
table = gather_csv(snakemake.input.parts)
write_csv(snakemake.output.table, table)
log.info("%d rows from %d tables", len(table), len(snakemake.input.parts))
