# Stage: Fig. 5 tailored Bloch oscillations. Inverse-designed chains (results/chains/<design>.csv,
# used by scenes like any chain), the design search behind them, the BO table and Fig. 5.


include: "design_common.smk"


rule design_chain:
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
    wildcard_constraints:
        chain="|".join(DESIGNS) or "(?!)",
    params:
        code=CODE,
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
        chain="|".join(DESIGNS_SEARCHED) or "(?!)",
    params:
        code=CODE,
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


rule bloch_table:
    input:
        sims=lambda w: [f"results/sims/{s}.h5" for s in bloch_scenes()],
        chains=lambda w: [f"results/chains/{scene(s)['chain']}.csv" for s in bloch_scenes()],
        claims="data_ref/fig5_claims.csv",
    output:
        table=report("results/tables/bloch_oscillations.csv", caption="../report/bloch_oscillations.rst",
                     category="Tables"),
    params:
        code=CODE,
        scenes=bloch_scene_params,
        designs=bloch_designs,
    log:
        "logs/bloch_table.log",
    benchmark:
        "results/benchmarks/rules/bloch_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/bloch_table.py"


rule fig5:
    input:
        psd=lambda w: [f"results/psd/{s}.h5" for s in fig5_scenes("chirp")],
        band_edges=lambda w: [f"results/tables/band_edges_{scene(s)['chain']}.csv" for s in fig5_scenes("chirp")],
        chains=lambda w: [f"results/chains/{scene(s)['chain']}.csv" for s in fig5_scenes("chirp")],
        sims=lambda w: [f"results/sims/{s}.h5" for s in fig5_scenes("gmsp")],
        bloch="results/tables/bloch_oscillations.csv",
    output:
        png=report("results/figures/fig5.png", caption="../report/fig5.rst", category="Figures"),
        pdf="results/figures/fig5.pdf",
    params:
        code=CODE,
        psd_scenes=lambda w: fig5_scenes("chirp"),
        pulse_scenes=lambda w: fig5_scenes("gmsp"),
        f_range_hz=config["figures"]["f_range_hz"],
        psd_decades=config["figures"]["psd_decades"],
        t_max_s=config["figures"]["t_max_s"],
        provenance=fig5_provenance,
    log:
        "logs/fig5.log",
    benchmark:
        "results/benchmarks/rules/fig5.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/fig5.py"


ALL_TARGETS.extend(f"results/chains/{d}.csv" for d in DESIGNS)
ALL_TARGETS.extend(f"results/tables/design_search_{d}.csv" for d in DESIGNS_SEARCHED)
PRODUCTS["bloch"] = lambda s: ["results/tables/bloch_oscillations.csv"]
PRODUCTS["fig5"] = lambda s: ["results/figures/fig5.png", "results/figures/fig5.pdf"]
