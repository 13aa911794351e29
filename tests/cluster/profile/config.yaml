# Test-only overrides of profiles/slurm for the one-node cluster of tests/cluster/local_slurm.sh,
# used as `snakemake --profile profiles/slurm --workflow-profile tests/cluster/profile`
# (Snakemake reads both; values set here win). Everything else comes from profiles/slurm.
slurm-init-seconds-before-status-checks: 1   # first squeue 1 s after submission (default 40 s)
slurm-status-command: squeue                  # no accounting daemon: sacct answers "accounting storage is disabled"
max-status-checks-per-second: 10
latency-wait: 5                               # one host, one file system: outputs are there when the job ends
jobs: 4
slurm-keep-successful-logs: true              # the tests read the group job's SLURM log
