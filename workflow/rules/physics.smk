# Stage: physics (granular_wsl.physics): the contact law (Eq. 1-2), the chains with their band
# edges (Eq. 6), the linear eigenmodes (Eq. 5) and the WSL states among them.


rule contact_law:
    output:
        table="results/tables/contact_law.csv",
    params:
        code=CODE["physics"],
        material=config["material"],
        precompression_N=config["precompression_N"],
        eccentricity=config["contact_law"]["eccentricity"],
        n_angles=config["contact_law"]["table_n_angles"],
    log:
        "logs/contact_law.log",
    benchmark:
        "results/benchmarks/rules/contact_law.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/contact_law.py"


ALL_TARGETS.append("results/tables/contact_law.csv")

rule chain:
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
    wildcard_constraints:
        chain=_one_of(CHAINS),
    params:
        code=CODE["physics"],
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

rule eigenmodes:
    input:
        chain="results/chains/{chain}.csv",
    output:
        table="results/tables/eigenmodes_{chain}.csv",
    params:
        code=CODE["physics"],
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
        code=CODE["analysis"],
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
