# Stage: numerics (issue 3): error against run time of every integrator, and the stability suite.
# Both are quick (~10 s and ~5 s CPU, README "Numerics"); they need no other product.


include: "numerics_common.smk"


rule work_precision:
    output:
        table="results/benchmarks/work_precision.csv",
        png=report("results/figures/work_precision.png", caption="../report/work_precision.rst", category="Numerics"),
        pdf="results/figures/work_precision.pdf",
    params:
        code=CODE,
        wp=numerics_wp_params,
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
        damping_tau_s=config["damping_tau_s"],
        angles_deg=numerics_wp_angles,
    log:
        "logs/numerics/work_precision.log",
    benchmark:
        "results/benchmarks/rules/work_precision.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/work_precision.py"


rule stability:
    output:
        table="results/tables/stability.csv",
    params:
        code=CODE,
        stability=numerics_stability_params,
    log:
        "logs/numerics/stability.log",
    benchmark:
        "results/benchmarks/rules/stability.tsv"
    conda:
        "../envs/granular-wsl.yaml"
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
