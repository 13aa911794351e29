# Stage: synthetic LDV experiment (paper Sec. II), real recordings in the same format, the
# comparison with the simulation (paper Sec. IV A) and a sweep of the noise level.
# Scenes opt in with `experiment` in their products. Getters: common_experiment.smk.


include: "common_experiment.smk"


rule ldv_record:
    # One acquisition per particle from the simulated velocities, written in format granular-wsl-ldv/1.
    input:
        sim="results/sims/{scene}.h5",
    output:
        manifest="results/experiment/recordings/{scene}/manifest.csv",
    log:
        "logs/ldv_record/{scene}.log",
    benchmark:
        "results/benchmarks/rules/ldv_record/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["experiment"],
        ldv=ldv_settings,
    script:
        "../scripts/experiment.py"


rule experiment:
    # Recordings (synthetic or real) -> axial velocity -> the simulation's PSD, WSL picking and space-time map.
    input:
        manifest=ldv_manifest,
        files=ldv_data_files,
        chain=scene_chain_csv,
    output:
        data="results/experiment/{scene}.h5",
        psd="results/experiment/psd/{scene}.h5",
        wsl="results/experiment/wsl_{scene}.csv",
        spacetime="results/experiment/spacetime/{scene}.h5",
    log:
        "logs/experiment/{scene}.log",
    benchmark:
        "results/benchmarks/rules/experiment/{scene}.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["experiment"],
        scene=experiment_scene_settings,
        # |v| maxima over the same time blocks as rule spacetime (10 simulation samples)
        block_s=lambda w: 10 * float(scene(w.scene)["solver"]["dt_sample_s"]),
    script:
        "../scripts/experiment.py"


rule experiment_vs_simulation:
    input:
        sim=lambda w: [f"results/wsl/psd_{s}.csv" for s in comparison_scenes()],
        exp=lambda w: [f"results/experiment/wsl_{s}.csv" for s in comparison_scenes()],
        paper="data_ref/wsl_frequencies.csv",
    output:
        table=report(
            "results/tables/experiment_vs_simulation.csv",
            caption="../report/experiment_vs_simulation.rst",
            category="Tables",
        ),
    log:
        "logs/experiment_vs_simulation.log",
    benchmark:
        "results/benchmarks/rules/experiment_vs_simulation.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["experiment_vs_simulation"],
        scenes=lambda w: comparison_scenes(),
        sources=lambda w: {s: ("real" if ldv_real_folder(s) else "synthetic") for s in comparison_scenes()},
        paper_comparison=comparison_paper,
        match_rel_distance=config["experiment"]["match_rel_distance"],
        physics=lambda w: [scene_physics(s) for s in comparison_scenes()],
    script:
        "../scripts/experiment_vs_simulation.py"


rule noise_sweep:
    input:
        sim=lambda w: f"results/sims/{config['experiment']['noise_sweep']['scene']}.h5",
        chain=lambda w: f"results/chains/{scene(config['experiment']['noise_sweep']['scene'])['chain']}.csv",
        sim_wsl=lambda w: f"results/wsl/psd_{config['experiment']['noise_sweep']['scene']}.csv",
    output:
        table=report("results/tables/noise_sweep.csv", caption="../report/noise_sweep_table.rst", category="Tables"),
        summary=report(
            "results/tables/noise_sweep_summary.csv", caption="../report/noise_sweep_summary.rst", category="Tables"
        ),
        png=report("results/figures/noise_sweep.png", caption="../report/noise_sweep.rst", category="Figures"),
        pdf="results/figures/noise_sweep.pdf",
    log:
        "logs/noise_sweep.log",
    benchmark:
        "results/benchmarks/rules/noise_sweep.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    params:
        code=CODE["noise_sweep"],
        ldv=ldv_settings,
        sweep=config["experiment"]["noise_sweep"],
        scene=sweep_scene_settings,
    script:
        "../scripts/noise_sweep.py"


PRODUCTS["experiment"] = _experiment_products
GATHERED["experiment"] = _experiment_gathered
if config["experiment"]["noise_sweep"]["scene"] in scenes_with("wsl_peaks"):
    ALL_TARGETS.extend(
        [
            "results/tables/noise_sweep.csv",
            "results/tables/noise_sweep_summary.csv",
            "results/figures/noise_sweep.png",
            "results/figures/noise_sweep.pdf",
        ]
    )
