# Stage: verification of the integrators (granular_wsl.studies.work_precision, .stability): error
# against run time of every method, and the stiff and extreme cases, each on the problem of the
# scene named by numerics.<section>.scene (its chain, material, F0, boundary, damping, drive).


include: "common_verification.smk"


rule work_precision:
    input:
        chain=verification_chain_csv("work_precision"),
        kernels=["results/benchmarks/kernels/explicit.csv", "results/benchmarks/kernels/implicit.csv"],
        peers=config["numerics"]["work_precision"]["peers_table"] or [],
    output:
        table="results/benchmarks/work_precision.csv",
        png=report("results/figures/work_precision.png", caption="../report/work_precision.rst", category="Numerics"),
        pdf="results/figures/work_precision.pdf",
    log:
        "logs/numerics/work_precision.log",
    benchmark:
        "results/benchmarks/rules/work_precision.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["work_precision"],
        wp=numerics_wp_params,
        scene=verification_scene("work_precision"),
        eccentricity=config["contact_law"]["eccentricity"],
    script:
        "../scripts/work_precision.py"


rule stability:
    input:
        chain=verification_chain_csv("stability"),
        kernels=["results/benchmarks/kernels/explicit.csv", "results/benchmarks/kernels/implicit.csv"],
    output:
        table="results/tables/stability.csv",
    log:
        "logs/numerics/stability.log",
    benchmark:
        "results/benchmarks/rules/stability.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["stability"],
        stability=numerics_stability_params,
        scene=verification_scene("stability"),
        eccentricity=config["contact_law"]["eccentricity"],
    script:
        "../scripts/stability.py"


ALL_TARGETS.extend(
    [
        "results/benchmarks/work_precision.csv",
        "results/figures/work_precision.png",
        "results/figures/work_precision.pdf",
        "results/tables/stability.csv",
    ]
)
