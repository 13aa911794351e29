# Stage: integrate (granular_wsl.integrate): nonlinear simulation of Eq. (4) with (6a)/(6b) and damping.
# Every job that integrates takes a table of rule compile_kernels as input: in a fresh environment
# each compiled kernel is compiled once, not by jobs side by side (twice the CPU, measured by
# benchmarks/pipeline.py kernels). compile_kernels reruns only with the integrators' code, and
# then so does every such job (CODE["compile_kernels"], common.smk). Not ancient(): Snakemake does
# not check a job behind a rerunning one through an ancient() input for its own changes
# (snakemake/snakemake#4166), so an edit of the integrators would leave the simulations stale.


rule simulate:
    input:
        chain=scene_chain_csv,
        kernels="results/benchmarks/kernels/explicit.csv",
    output:
        sim="results/sims/{scene}.h5",
    log:
        "logs/simulate/{scene}.log",
    benchmark:
        "results/benchmarks/rules/simulate/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["simulate"],
        scene=sim_params,
    script:
        "../scripts/simulate.py"


rule simulate_full_model:
    # The reference for a scene that drops part of the model: the same scene with Eq. (4) in full.
    input:
        chain=scene_chain_csv,
        kernels="results/benchmarks/kernels/explicit.csv",
    output:
        sim="results/sims/full_model/{scene}.h5",
    log:
        "logs/simulate_full_model/{scene}.log",
    benchmark:
        "results/benchmarks/rules/simulate_full_model/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["simulate"],
        scene=sim_params,
        full_model_tau_s=scene_full_tau,
    script:
        "../scripts/simulate.py"


rule compile_kernels:
    # One job per group of integrate.warm.KERNEL_GROUPS, each compiled kernel called once on the
    # paper's printed chain (data_ref/): it depends on the integrators' code and on no chain,
    # scene or material of the config; the batch group also on the Monte Carlo's lane count
    # (a kernel per count; only a Monte Carlo of lanes > 1 takes its table: batch_kernel_tables).
    input:
        parameters="data_ref/model_parameters.csv",
        angles="data_ref/contact_angles.csv",
    output:
        table="results/benchmarks/kernels/{group}.csv",
    log:
        "logs/compile_kernels/{group}.log",
    benchmark:
        "results/benchmarks/rules/compile_kernels/{group}.tsv"
    wildcard_constraints:
        group="explicit|batch|implicit",
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["compile_kernels"],
        duration_s=config["numerics"]["compile_kernels"]["sweep_s"],
        run_s=config["numerics"]["compile_kernels"]["run_s"],
        lanes=lambda w: batch_lanes() if w.group == "batch" else 16,
    script:
        "../scripts/compile_kernels.py"
