# Stage 3: the linearised chain, Eq. (5) with (6a)/(6b): eigenmodes and eigen WSLs.


rule eigenmodes:
    input:
        chain="results/chains/{chain}.csv",
    output:
        table="results/tables/eigenmodes_{chain}.csv",
    params:
        code=CODE,
        material=config["material"],
        precompression_N=config["precompression_N"],
        boundary=config["boundary"],
    log:
        "logs/eigenmodes/{chain}.log",
    benchmark:
        "results/benchmarks/rules/eigenmodes/{chain}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/eigenmodes.py"


rule wsl_eigen:
    input:
        chain=scene_chain_csv,
    output:
        table="results/wsl/eigen_{scene}.csv",
    params:
        code=CODE,
        scene=scene_params,
    log:
        "logs/wsl_eigen/{scene}.log",
    benchmark:
        "results/benchmarks/rules/wsl_eigen/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/wsl_eigen.py"


ALL_TARGETS.extend(f"results/tables/eigenmodes_{c}.csv" for c in CHAINS)
PRODUCTS["eigen"] = lambda s: [
    f"results/tables/eigenmodes_{scene(s)['chain']}.csv",
    f"results/wsl/eigen_{s}.csv",
]
