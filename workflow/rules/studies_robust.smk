# Stage: robust Fig. 5 design. Per design family and angle resolution, the design of the search
# grid (results/tables/design_search_<family>.csv) least sensitive to angle errors, against the
# current fit under the same Monte Carlo.


include: "common_robust.smk"


rule robust_design:
    input:
        searches=robust_searches,
        fits=robust_fits,
        claims="data_ref/fig5_claims.csv",
    output:
        table=report("results/tables/robust_design.csv", caption="../report/robust_design.rst", category="Studies"),
        objective="results/tables/robust_design_objective.csv",
        png=report("results/figures/robust_design.png", caption="../report/robust_design.rst", category="Studies"),
        pdf="results/figures/robust_design.pdf",
    log:
        "logs/robust_design.log",
    benchmark:
        "results/benchmarks/rules/robust_design.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["robust_design"],
        settings=ROBUST,
        designs=robust_designs,
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
        eccentricity=config["contact_law"]["eccentricity"],
        damping_tau_s=config["damping_tau_s"],
    script:
        "../scripts/robust_design.py"


if ROBUST_FAMILIES:
    ALL_TARGETS.extend(["results/tables/robust_design.csv", "results/figures/robust_design.png"])
