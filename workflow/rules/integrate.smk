# Stage: integrate (granular_wsl.integrate): nonlinear simulation of Eq. (4) with (6a)/(6b) and damping.


rule simulate:
    input:
        unpack(needs_wsl_table),
        chain=scene_chain_csv,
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
