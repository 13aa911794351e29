# Stage: physics (granular_wsl.physics): the contact law (Eq. 1-2), the chains with their band
# edges (Eq. 6) and linear eigenmodes (Eq. 5), and the WSL states among a scene's eigenmodes.


rule contact_law:
    output:
        table="results/tables/contact_law.csv",
    log:
        "logs/contact_law.log",
    benchmark:
        "results/benchmarks/rules/contact_law.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["contact_law"],
        material=config["material"],
        precompression_N=config["precompression_N"],
        eccentricity=config["contact_law"]["eccentricity"],
        n_angles=config["contact_law"]["table_n_angles"],
    script:
        "../scripts/contact_law.py"


ALL_TARGETS.append("results/tables/contact_law.csv")


rule chain:
    # One job per chain: its contact table, local band edges and eigenmodes, at the chain's own
    # material, F0 and boundary (chains.<chain>, else the global ones).
    output:
        chain="results/chains/{chain}.csv",
        band_edges="results/tables/band_edges_{chain}.csv",
        eigenmodes="results/tables/eigenmodes_{chain}.csv",
    log:
        "logs/chain/{chain}.log",
    benchmark:
        "results/benchmarks/rules/chain/{chain}.tsv"
    wildcard_constraints:
        chain=_one_of(CHAINS),
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["chain"],
        angles_deg=lambda w: config["chains"][w.chain]["angles_deg"],
        material=chain_setting("material"),
        precompression_N=chain_setting("precompression_N"),
        boundary=chain_setting("boundary"),
        eccentricity=chain_setting("eccentricity"),
    script:
        "../scripts/chain.py"


ALL_TARGETS.extend(f"results/{f}" for c in CHAINS for f in (f"chains/{c}.csv", f"tables/eigenmodes_{c}.csv"))


rule wsl_eigen:
    # A scene's eigenmodes and the WSL states among them, at the scene's material, F0 and boundary.
    input:
        chain=scene_chain_csv,
    output:
        table="results/wsl/eigen_{scene}.csv",
        eigenmodes="results/eigenmodes/{scene}.csv",
    log:
        "logs/wsl_eigen/{scene}.log",
    benchmark:
        "results/benchmarks/rules/wsl_eigen/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["wsl_eigen"],
        scene=eigen_params,
    script:
        "../scripts/wsl_eigen.py"


PRODUCTS["eigen"] = lambda s: [f"results/wsl/eigen_{s}.csv", f"results/eigenmodes/{s}.csv"]
