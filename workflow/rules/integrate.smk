# Stage: integrate (granular_wsl.integrate): nonlinear simulation of Eq. (4) with (6a)/(6b) and damping.


rule simulate:
    input:
        unpack(needs_wsl_table),
        chain=scene_chain_csv,
        kernels="results/benchmarks/kernels/explicit.csv",
    output:
        sim="results/sims/{scene}.h5",
    params:
        code=CODE["integrate"],
        scene=scene_params,
    log:
        "logs/simulate/{scene}.log",
    benchmark:
        "results/benchmarks/rules/simulate/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/simulate.py"


rule simulate_full_model:
    # The reference for a scene that drops part of the model: the same scene with Eq. (4) in full.
    input:
        unpack(needs_wsl_table),
        chain=scene_chain_csv,
        kernels="results/benchmarks/kernels/explicit.csv",
    output:
        sim="results/sims/full_model/{scene}.h5",
    params:
        code=CODE["integrate"],
        scene=scene_params,
        full_model_tau_s=scene_full_tau,
    log:
        "logs/simulate_full_model/{scene}.log",
    benchmark:
        "results/benchmarks/rules/simulate_full_model/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/simulate.py"


rule compile_kernels:
    # One job per group of integrate.warm.KERNEL_GROUPS, before every job that integrates: each
    # compiled kernel is compiled once (numba cache=True), not by several jobs side by side.
    input:
        chain=lambda w: verification_chain_csv("stability"),
    output:
        table="results/benchmarks/kernels/{group}.csv",
    wildcard_constraints:
        group="explicit|implicit",
    params:
        code=CODE["integrate"],
        scene=lambda w: verification_scene("stability"),
        eccentricity=config["contact_law"]["eccentricity"],
        duration_s=config["numerics"]["compile_kernels"]["sweep_s"],
        run_s=config["numerics"]["compile_kernels"]["run_s"],
    log:
        "logs/compile_kernels/{group}.log",
    benchmark:
        "results/benchmarks/rules/compile_kernels/{group}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/compile_kernels.py"
