# Stage: Fig. 5 tailored Bloch oscillations. Inverse-designed chains (results/chains/<design>.csv,
# used by scenes like any chain); for a design with a search: block, the grid search and the fit
# to the paper's claims (data_ref/fig5_claims.csv) that give its parameters; the BO table and Fig. 5.


include: "common_design.smk"


rule design_chain:
    input:
        unpack(design_fit_input),
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
    wildcard_constraints:
        chain=_one_of(DESIGNS),
    params:
        code=CODE["studies"],
        design=design_settings,
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
        eccentricity=config["contact_law"]["eccentricity"],
    log:
        "logs/design_chain/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_chain/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/design_chain.py"


rule design_search:
    input:
        claims="data_ref/fig5_claims.csv",
    output:
        table=report("results/tables/design_search_{chain}.csv", caption="../report/design_search.rst",
                     category="Tables"),
    wildcard_constraints:
        chain=_one_of(DESIGNS_SEARCHED),
    params:
        code=CODE["studies"],
        design=design_settings,
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
        eccentricity=config["contact_law"]["eccentricity"],
        damping_tau_s=config["damping_tau_s"],
    log:
        "logs/design_search/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_search/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/design_search.py"


rule design_fit:
    input:
        unpack(design_fit_inputs),
        claims="data_ref/fig5_claims.csv",
    output:
        fit=report("results/tables/design_fit_{chain}.csv", caption="../report/design_fit.rst",
                   category="Tables"),
    wildcard_constraints:
        chain=_one_of(DESIGNS_FITTED),
    params:
        code=CODE["studies"],
        design=design_settings,
        plan=design_fit_plan,
    log:
        "logs/design_fit/{chain}.log",
    benchmark:
        "results/benchmarks/rules/design_fit/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/design_fit.py"


rule bloch_table:
    input:
        sims=lambda w: [f"results/sims/{s}.h5" for s in bloch_scenes()],
        chains=lambda w: [f"results/chains/{scene(s)['chain']}.csv" for s in bloch_scenes()],
        fits=lambda w: sorted(set(bloch_fit_files(w).values())),
        claims="data_ref/fig5_claims.csv",
    output:
        table=report("results/tables/bloch_oscillations.csv", caption="../report/bloch_oscillations.rst",
                     category="Tables"),
    params:
        code=CODE["studies"],
        scenes=bloch_scene_params,
        designs=bloch_designs,
        fit_of=bloch_fit_files,
    log:
        "logs/bloch_table.log",
    benchmark:
        "results/benchmarks/rules/bloch_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/bloch_table.py"


ALL_TARGETS.extend(f"results/chains/{d}.csv" for d in DESIGNS)
ALL_TARGETS.extend(f"results/tables/design_search_{d}.csv" for d in DESIGNS_SEARCHED)
ALL_TARGETS.extend(f"results/tables/design_fit_{d}.csv" for d in DESIGNS_FITTED)
PRODUCTS["bloch"] = lambda s: ["results/tables/bloch_oscillations.csv"]
