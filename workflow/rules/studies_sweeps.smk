# Studies beyond the paper: angle-tolerance and drive-amplitude sweeps (Snakemake parameter
# spaces, snakemake.utils.Paramspace over the grids of config `sweeps`), calibration of
# physical parameters to the WSLs, and the claim audit.


include: "common_sweeps.smk"


rule sweep_angle_tolerance:
    input:
        kernels=batch_kernel_tables,
    output:
        table=f"results/sweeps/angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.csv",
    log:
        f"logs/sweep_angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/rules/sweep_angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    resources:
        runtime=10 if not SWEEPS["full_size"] else 60,
        mem_mb=1000,
    params:
        code=CODE["sweep_angle_tolerance"],
        physics=studies_physics(),
        sweep=studies_sweep_settings(),
        point=angle_space_point,
    script:
        "../scripts/sweep_angle_tolerance.py"


rule sweep_amplitude:
    input:
        kernels="results/benchmarks/kernels/explicit.csv",
    output:
        table=f"results/sweeps/amplitude/{AMP_SPACE.wildcard_pattern}.csv",
    log:
        f"logs/sweep_amplitude/{AMP_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/rules/sweep_amplitude/{AMP_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    resources:
        runtime=10,
        mem_mb=1000,
    params:
        code=CODE["sweep_amplitude"],
        physics=studies_physics(),
        sweep=studies_sweep_settings(),
        point=amplitude_space_point,
    script:
        "../scripts/sweep_amplitude.py"


rule angle_tolerance_table:
    input:
        parts=expand("results/sweeps/angle_tolerance/{params}.csv", params=ANGLE_SPACE.instance_patterns),
    output:
        table="results/tables/angle_tolerance.csv",
        summary="results/tables/angle_tolerance_summary.csv",
        png=report(
            "results/figures/sweep_angle_tolerance.png",
            caption="../report/sweep_angle_tolerance.rst",
            category="Studies",
        ),
        pdf="results/figures/sweep_angle_tolerance.pdf",
    log:
        "logs/angle_tolerance_table/angle_tolerance_table.log",
    benchmark:
        "results/benchmarks/rules/angle_tolerance_table/angle_tolerance_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["sweep_table"],
        study="angle_tolerance",
        half_width_deg=config["calibration"]["angle_half_width_deg"],
        settings=sweep_settings_for_figure(),
    script:
        "../scripts/sweep_table.py"


rule amplitude_sweep_table:
    input:
        parts=expand("results/sweeps/amplitude/{params}.csv", params=AMP_SPACE.instance_patterns),
    output:
        table="results/tables/amplitude_sweep.csv",
        summary="results/tables/amplitude_sweep_summary.csv",
        png=report("results/figures/sweep_amplitude.png", caption="../report/sweep_amplitude.rst", category="Studies"),
        pdf="results/figures/sweep_amplitude.pdf",
    log:
        "logs/amplitude_sweep_table/amplitude_sweep_table.log",
    benchmark:
        "results/benchmarks/rules/amplitude_sweep_table/amplitude_sweep_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["sweep_table"],
        study="amplitude",
        half_width_deg=config["calibration"]["angle_half_width_deg"],
        settings=sweep_settings_for_figure(),
    script:
        "../scripts/sweep_table.py"


rule calibration:
    input:
        angle_table="results/tables/angle_tolerance.csv",
        paper="data_ref/wsl_frequencies.csv",
    output:
        table="results/tables/calibration.csv",
        residuals="results/tables/calibration_residuals.csv",
        sensitivity="results/tables/calibration_sensitivity.csv",
        png=report("results/figures/calibration.png", caption="../report/calibration.rst", category="Studies"),
        pdf="results/figures/calibration.pdf",
    log:
        "logs/calibration/calibration.log",
    benchmark:
        "results/benchmarks/rules/calibration/calibration.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["calibration"],
        physics=studies_physics(),
        calibration=config["calibration"],
    script:
        "../scripts/calibration.py"


rule claims:
    input:
        claims="data_ref/claims.csv",
        parameters="data_ref/model_parameters.csv",
        paper_wsl="data_ref/wsl_frequencies.csv",
        sim=f"results/sims/{config['claims']['scene']}.h5" if CLAIMS_ON else [],
        calibration="results/tables/calibration.csv",
        amplitude="results/tables/amplitude_sweep_summary.csv",
    output:
        table=report("results/tables/claims.csv", caption="../report/claims.rst", category="Studies"),
    log:
        "logs/claims/claims.log",
    benchmark:
        "results/benchmarks/rules/claims/claims.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["claims"],
        physics=studies_physics(),
        claims=config["claims"],
        damping_tau_s=config["damping_tau_s"],
    script:
        "../scripts/claims.py"


if STUDIES_ON:
    ALL_TARGETS.extend(
        [
            "results/tables/angle_tolerance.csv",
            "results/tables/amplitude_sweep.csv",
            "results/figures/sweep_angle_tolerance.png",
            "results/figures/sweep_amplitude.png",
            "results/tables/calibration.csv",
        ]
    )
if CLAIMS_ON:
    ALL_TARGETS.append("results/tables/claims.csv")
