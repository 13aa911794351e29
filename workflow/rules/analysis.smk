# Stage: analysis (granular_wsl.analysis): per scene the PSD map with its WSL peaks, the space-time
# map and the cost of a simplified model; gathered over the scenes, the WSL table and the
# model-error table. Consumers read the per-scene tables; the gathered ones are for people.


rule psd:
    input:
        sim="results/sims/{scene}.h5",
        chain=scene_chain_csv,
    output:
        psd="results/psd/{scene}.h5",
        wsl="results/wsl/psd_{scene}.csv",
    log:
        "logs/psd/{scene}.log",
    benchmark:
        "results/benchmarks/rules/psd/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["psd"],
        scene=scene_params,
    script:
        "../scripts/psd.py"


rule wsl_table:
    # Gathered: its solver-error column comes from the work-precision report, which no per-scene
    # table needs.
    input:
        psd=lambda w: [f"results/wsl/psd_{s}.csv" for s in scenes_with("wsl_peaks")],
        eigen=lambda w: [f"results/wsl/eigen_{s}.csv" for s in scenes_with("wsl_peaks")],
        paper="data_ref/wsl_frequencies.csv",
        work_precision="results/benchmarks/work_precision.csv",
    output:
        table="results/tables/wsl_peaks.csv",
    log:
        "logs/wsl_table.log",
    benchmark:
        "results/benchmarks/rules/wsl_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["wsl_table"],
        scenes=lambda w: scenes_with("wsl_peaks"),
        paper_ref=lambda w: {s: scene(s)["paper_ref"] for s in scenes_with("wsl_peaks")},
        physics=lambda w: [scene_physics(s) for s in scenes_with("wsl_peaks")],
    script:
        "../scripts/wsl_table.py"


rule model_error:
    input:
        sim="results/sims/{scene}.h5",
        full="results/sims/full_model/{scene}.h5",
    output:
        table="results/model_error/{scene}.csv",
    log:
        "logs/model_error/{scene}.log",
    benchmark:
        "results/benchmarks/rules/model_error/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["model_error"],
        psd=lambda w: scene(w.scene)["psd"],
        physics=lambda w: scene_physics(w.scene),
    script:
        "../scripts/model_error.py"


rule model_error_table:
    input:
        parts=lambda w: [f"results/model_error/{s}.csv" for s in scenes_with("model_error")],
    output:
        table="results/tables/model_error.csv",
    log:
        "logs/model_error_table.log",
    benchmark:
        "results/benchmarks/rules/model_error_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["gather_table"],
        physics=lambda w: [scene_physics(s) for s in scenes_with("model_error")],
    script:
        "../scripts/gather_table.py"


PRODUCTS["psd"] = lambda s: [f"results/psd/{s}.h5"]
PRODUCTS["wsl_peaks"] = lambda s: [f"results/wsl/psd_{s}.csv", f"results/wsl/eigen_{s}.csv"]
GATHERED["wsl_peaks"] = lambda: ["results/tables/wsl_peaks.csv"]
PRODUCTS["model_error"] = lambda s: [f"results/model_error/{s}.csv"]
GATHERED["model_error"] = lambda: ["results/tables/model_error.csv"]


rule spacetime:
    input:
        sim="results/sims/{scene}.h5",
    output:
        data="results/spacetime/{scene}.h5",
    log:
        "logs/spacetime/{scene}.log",
    benchmark:
        "results/benchmarks/rules/spacetime/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["spacetime"],
        decimate=10,
    script:
        "../scripts/spacetime.py"


PRODUCTS["spacetime"] = lambda s: [f"results/spacetime/{s}.h5"]
