# Overlay for the full-size sweeps: snakemake --cores 2 [targets] --configfile workflow/config/sweeps_full_size.yaml
# (merged over config.yaml; put it after the targets: --configfile takes several files). The compiled
# batch integrator (granular_wsl.fast) makes the nonlinear points cheap; grids: the `full` ones of workflow/schemas/sweeps.schema.yaml.
sweeps:
  full_size: true
  solver: {method: dop853-numba}
