# Snakemake profile for a SLURM cluster through snakemake-executor-plugin-slurm
# (pip install -e ".[slurm]"; tested with plugin 2.8.0 and Snakemake 9.27).
#   snakemake --profile profiles/slurm                 # the whole pipeline
#   snakemake --profile profiles/slurm -n              # what would be submitted, with resources
# Site settings (account, partition, QoS) belong on the command line or in your own copy:
#   snakemake --profile profiles/slurm --default-resources slurm_account=<acct> slurm_partition=<part>
# See profiles/README.md for the sizing below and what is not tested here.
executor: slurm
jobs: 200                     # SLURM jobs queued or running at once
latency-wait: 60              # s to wait for outputs to appear on the shared file system
retries: 2                    # resubmit a failed job twice; memory and time grow with `attempt`
rerun-incomplete: true        # a job lost with its node is rerun, never reused
keep-going: true              # one failed sweep point does not stop the others
max-jobs-per-second: 10       # sbatch calls per second
max-status-checks-per-second: 1
# Jobs run in the submitting Python environment (a venv on the shared file system); with conda
# on the nodes add `--sdm conda` (workflow/envs/granular-wsl.yaml).

# Measured on the development machine (results/benchmarks/rules/*.tsv): every job of the default
# configuration takes < 1 min wall and < 300 MB RSS; the limits below leave 5-10x headroom
# for full-size sweeps and slower nodes. runtime in minutes, mem_mb in MB.
default-resources:
  runtime: "10 * attempt"
  mem_mb: "1000 * attempt"
  cpus_per_task: 1
set-resources:
  simulate:
    runtime: "30 * attempt"
    mem_mb: "2000 * attempt"
  simulate_full_model:
    runtime: "30 * attempt"
    mem_mb: "2000 * attempt"
  sweep_amplitude:             # per point; a group job asks for the sum over its points
    runtime: "10 * attempt"
    mem_mb: "2000 * attempt"
  sweep_angle_tolerance:
    runtime: "10 * attempt"
    mem_mb: "2000 * attempt"
  design_search:
    runtime: "60 * attempt"
    mem_mb: "2000 * attempt"
  work_precision:
    runtime: "60 * attempt"
    mem_mb: "2000 * attempt"
  calibration:
    runtime: "60 * attempt"
    mem_mb: "2000 * attempt"

# Thousands of sweep points: each job is a few seconds of work after several seconds of Snakemake
# and Python start-up, so submit them in batches of 20 per SLURM job (`group-components`).
# Snakemake sizes a group job for its members running side by side (20 CPUs, 20 x mem_mb) unless
# a per-job limit is given, but the plugin (2.8.0) runs a group's members one after another
# (it starts the job's Snakemake with --jobs 1). So `resources` caps every SLURM job at 1 CPU and
# `set-resource-scopes` makes that a per-job cap (not one on all running jobs together): a group
# job then asks for 1 CPU, the largest member's mem_mb and the sum of the members' runtimes
# (20 x 10 min). Rules asking for more than 1 CPU would need this cap raised.
groups:
  - sweep_amplitude=sweeps
  - sweep_angle_tolerance=sweeps
group-components:
  - sweeps=20
resources:
  - cpus_per_task=1
set-resource-scopes:
  - cpus_per_task=local
