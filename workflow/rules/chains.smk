# Stage 2: chains from their contact angles; static state and local band edges (Eq. 6).


rule chain:
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
    wildcard_constraints:
        chain="|".join(CHAINS) or "(?!)",
    params:
        code=CODE,
        angles_deg=lambda w: config["chains"][w.chain]["angles_deg"],
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
        eccentricity=config["contact_law"]["eccentricity"],
    log:
        "logs/chain/{chain}.log",
    benchmark:
        "results/benchmarks/rules/chain/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/chain.py"


ALL_TARGETS.extend(f"results/chains/{c}.csv" for c in CHAINS)
