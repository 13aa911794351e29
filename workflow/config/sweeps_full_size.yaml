# Overlay for the full-size sweeps: snakemake --cores 2 --configfile workflow/config/sweeps_full_size.yaml
# (merged over config.yaml). The compiled batch integrator (granular_wsl.fast) makes the
# nonlinear points cheap; the grids are the `full` ones of workflow/schemas/sweeps.schema.yaml.
sweeps:
  full_size: true
  solver: {method: dop853-numba}
