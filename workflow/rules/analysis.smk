# Stage: analysis (granular_wsl.analysis): PSD maps, WSL peak picking, the WSL table, space-time
# maps and the cost of simplified models.


rule psd:
    input:
        sim="results/sims/{scene}.h5",
    output:
        psd="results/psd/{scene}.h5",
    params:
        code=CODE["analysis"],
        psd=lambda w: scene(w.scene)["psd"],
    log:
        "logs/psd/{scene}.log",
    benchmark:
        "results/benchmarks/rules/psd/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/psd.py"


rule wsl_psd:
    input:
        psd="results/psd/{scene}.h5",
        chain=scene_chain_csv,
    output:
        table="results/wsl/psd_{scene}.csv",
    params:
        code=CODE["analysis"],
        scene=scene_params,
    log:
        "logs/wsl_psd/{scene}.log",
    benchmark:
        "results/benchmarks/rules/wsl_psd/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/wsl_psd.py"


rule wsl_table:
    input:
        psd=lambda w: [f"results/wsl/psd_{s}.csv" for s in scenes_with("wsl_peaks")],
        eigen=lambda w: [f"results/wsl/eigen_{s}.csv" for s in scenes_with("wsl_peaks")],
        paper="data_ref/wsl_frequencies.csv",
        work_precision="results/benchmarks/work_precision.csv",
    output:
        table="results/tables/wsl_peaks.csv",
    params:
        code=CODE["analysis"],
        scenes=lambda w: scenes_with("wsl_peaks"),
        paper_ref=lambda w: {s: scene(s)["paper_ref"] for s in scenes_with("wsl_peaks")},
    log:
        "logs/wsl_table.log",
    benchmark:
        "results/benchmarks/rules/wsl_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/wsl_table.py"


rule model_error:
    input:
        sims=lambda w: [f"results/sims/{s}.h5" for s in scenes_with("model_error")],
        full=lambda w: [f"results/sims/full_model/{s}.h5" for s in scenes_with("model_error")],
    output:
        table="results/tables/model_error.csv",
    params:
        code=CODE["studies"],
        scenes=lambda w: scenes_with("model_error"),
        psd={s: scene(s)["psd"] for s in SCENES},
    log:
        "logs/model_error.log",
    benchmark:
        "results/benchmarks/rules/model_error.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/model_error.py"


PRODUCTS["psd"] = lambda s: [f"results/psd/{s}.h5"]
PRODUCTS["wsl_peaks"] = lambda s: ["results/tables/wsl_peaks.csv", f"results/wsl/psd_{s}.csv"]
PRODUCTS["model_error"] = lambda s: ["results/tables/model_error.csv"]


rule spacetime:
    input:
        sim="results/sims/{scene}.h5",
    output:
        data="results/spacetime/{scene}.h5",
    params:
        code=CODE["analysis"],
        decimate=10,
    log:
        "logs/spacetime/{scene}.log",
    benchmark:
        "results/benchmarks/rules/spacetime/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/spacetime.py"


PRODUCTS["spacetime"] = lambda s: [f"results/spacetime/{s}.h5"]
