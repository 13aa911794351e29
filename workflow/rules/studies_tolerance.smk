# Stage: analytic sensitivities of the linear chain to every angle and global parameter, and
# the angle-tolerance study built on them (first-order sigma vs Monte Carlo, tolerance budget).


include: "common_tolerance.smk"


rule sensitivities:
    input:
        chain="results/chains/{chain}.csv",
    output:
        table="results/tables/sensitivities_{chain}.csv",
    log:
        "logs/sensitivities/{chain}.log",
    benchmark:
        "results/benchmarks/rules/sensitivities/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["sensitivities"],
        material=chain_setting("material"),
        precompression_N=chain_setting("precompression_N"),
        boundary=chain_setting("boundary"),
        eccentricity=chain_setting("eccentricity"),
        wsl=config["wsl"],
        bo_scene=sensitivity_bo_scene,
    script:
        "../scripts/sensitivities.py"


rule tolerance_budget:
    input:
        chain=scene_chain_csv,
    output:
        budget="results/tables/tolerance_budget_{scene}.csv",
        mc="results/tables/tolerance_mc_{scene}.csv",
        check="results/tables/tolerance_budget_check_{scene}.csv",
        png=report(
            "results/figures/tolerance_budget_{scene}.png",
            caption="../report/tolerance_budget.rst",
            category="Studies",
        ),
        pdf="results/figures/tolerance_budget_{scene}.pdf",
    log:
        "logs/tolerance_budget/{scene}.log",
    benchmark:
        "results/benchmarks/rules/tolerance_budget/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["tolerance_budget"],
        scene=scene_params,
        eccentricity=config["contact_law"]["eccentricity"],
        settings=budget_settings,
    script:
        "../scripts/tolerance_budget.py"


ALL_TARGETS.extend(f"results/tables/sensitivities_{c}.csv" for c in SENS_CHAINS)
ALL_TARGETS.extend(f"results/tables/tolerance_budget_{s}.csv" for s in SENS_BUDGETS)
ALL_TARGETS.extend(f"results/figures/tolerance_budget_{s}.png" for s in SENS_BUDGETS)
