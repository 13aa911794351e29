# Stage: Fig. 5 tailored Bloch oscillations. Inverse-designed chains (results/chains/<design>.csv,
# used by scenes like any chain); for a design with a search: block, the grid search and the fit
# to the paper's claims (data_ref/fig5_claims.csv) that give its parameters; per scene its row of
# the BO table, and the table gathered from them.


include: "common_design.smk"


rule design_chain:
    # A design given by hand or derived from a fitted one (based_on, e.g. its angles rounded): its
    # angles (inverse Eq. 2/6), chain table, band edges and eigenmodes in one job.
    input:
        unpack(design_fit_input),
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
        eigenmodes="results/tables/eigenmodes_{chain}.csv",
    log:
        "logs/design_chain/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_chain/{chain}.tsv"
    wildcard_constraints:
        chain=_one_of([d for d in DESIGNS if d not in DESIGNS_FITTED]),
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["design_chain"],
        design=design_settings,
        material=chain_setting("material"),
        precompression_N=chain_setting("precompression_N"),
        boundary=chain_setting("boundary"),
        eccentricity=chain_setting("eccentricity"),
    script:
        "../scripts/design_chain.py"


rule design_search:
    input:
        claims="data_ref/fig5_claims.csv",
    output:
        table=report(
            "results/tables/design_search_{chain}.csv", caption="../report/design_search.rst", category="Tables"
        ),
    log:
        "logs/design_search/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_search/{chain}.tsv"
    wildcard_constraints:
        chain=_one_of(DESIGNS_SEARCHED),
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["design_search"],
        design=design_settings,
        material=chain_setting("material"),
        precompression_N=chain_setting("precompression_N"),
        boundary=chain_setting("boundary"),
        eccentricity=chain_setting("eccentricity"),
        damping_tau_s=config["damping_tau_s"],
    script:
        "../scripts/design_search.py"


rule design_fit:
    # A fitted design: its fit to the paper's claim (the least-mismatch feasible row of its search
    # table) and the chain it gives, in one job (the same outputs as rule design_chain, and the fit).
    input:
        unpack(design_fit_inputs),
        claims="data_ref/fig5_claims.csv",
    output:
        fit=report("results/tables/design_fit_{chain}.csv", caption="../report/design_fit.rst", category="Tables"),
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
        eigenmodes="results/tables/eigenmodes_{chain}.csv",
    log:
        "logs/design_fit/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_fit/{chain}.tsv"
    wildcard_constraints:
        chain=_one_of(DESIGNS_FITTED),
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["design_chain"],
        design=design_settings,
        plan=design_fit_plan,
        material=chain_setting("material"),
        precompression_N=chain_setting("precompression_N"),
        boundary=chain_setting("boundary"),
        eccentricity=chain_setting("eccentricity"),
    script:
        "../scripts/design_chain.py"


rule bloch:
    # One scene's row of the BO table: localisation range and BO period beside the paper's claim.
    input:
        unpack(bloch_fit_file),
        sim="results/sims/{scene}.h5",
        chain=scene_chain_csv,
        claims="data_ref/fig5_claims.csv",
    output:
        table="results/bloch/{scene}.csv",
    log:
        "logs/bloch/{scene}.log",
    benchmark:
        "results/benchmarks/rules/bloch/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["bloch"],
        scene=bloch_scene_params,
        design=bloch_design,
    script:
        "../scripts/bloch.py"


rule bloch_table:
    input:
        parts=lambda w: [f"results/bloch/{s}.csv" for s in bloch_scenes()],
    output:
        table=report(
            "results/tables/bloch_oscillations.csv", caption="../report/bloch_oscillations.rst", category="Tables"
        ),
    log:
        "logs/bloch_table.log",
    benchmark:
        "results/benchmarks/rules/bloch_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["gather_table"],
        physics=lambda w: [scene_physics(s) for s in bloch_scenes()],
    script:
        "../scripts/gather_table.py"


ALL_TARGETS.extend(f"results/chains/{d}.csv" for d in DESIGNS)
ALL_TARGETS.extend(f"results/tables/design_search_{d}.csv" for d in DESIGNS_SEARCHED)
ALL_TARGETS.extend(f"results/tables/design_fit_{d}.csv" for d in DESIGNS_FITTED)
PRODUCTS["bloch"] = lambda s: [f"results/bloch/{s}.csv"]
GATHERED["bloch"] = lambda: ["results/tables/bloch_oscillations.csv"]
