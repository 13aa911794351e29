# Stage 1: the contact law beta(alpha), Eq. (2), and k(alpha) at F0.


rule contact_law:
    output:
        table="results/tables/contact_law.csv",
    params:
        code=CODE,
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
