# Getters of the experiment and figures stages (kept apart from the rules, as snakemake --lint asks).
# Used by studies_experiment.smk and plotting.smk.
from granular_wsl.pipeline.recordings import recording_files
from granular_wsl.pipeline.scene import paper_comparison


def ldv_settings(wildcards):
    """The vibrometer settings of config section `experiment` (without the folders)."""
    e = config["experiment"]
    return {k: v for k, v in e.items() if k not in ("recordings", "noise_sweep", "match_rel_distance")}


def ldv_real_folder(scene_name):
    return (config["experiment"].get("recordings") or {}).get(scene_name)


# Every file a configured recordings folder's manifest names, read once before any job runs (a
# missing or malformed manifest is refused by the config check, pipeline.checks); each file is an
# input of rule experiment, so editing any recording reruns it.
_LDV_FILES = {
    s: [str(p) for p in recording_files(os.path.join(d, "manifest.csv"))]
    for s, d in (config["experiment"].get("recordings") or {}).items()
}


def ldv_manifest(wildcards):
    """Real recordings configured for the scene, else the synthetic ones."""
    real = ldv_real_folder(wildcards.scene)
    if real:
        return os.path.join(real, "manifest.csv")
    return f"results/experiment/recordings/{wildcards.scene}/manifest.csv"


def ldv_data_files(wildcards):
    """The data files the real recordings' manifest names (none for the synthetic ones, whose
    manifest, written last by rule ldv_record, carries each file's sha256)."""
    return _LDV_FILES.get(wildcards.scene, [None])[1:]


def _experiment_scene(name):
    sc = scene(name)
    real = ldv_real_folder(name)
    return {
        "scene": sc["scene"],
        "chain": sc["chain"],
        "psd": sc["psd"],
        "wsl": sc["wsl"],
        "material": sc["material"],
        "precompression_N": sc["precompression_N"],
        "boundary": sc["boundary"],
        "source": "real" if real else "synthetic",
        "recordings": real or f"results/experiment/recordings/{name}",
    }


def experiment_scene_settings(wildcards):
    return _experiment_scene(wildcards.scene)


def sweep_scene_settings(wildcards):
    return _experiment_scene(config["experiment"]["noise_sweep"]["scene"])


def comparison_scenes():
    return [s for s in scenes_with("experiment") if "wsl_peaks" in scene(s)["products"]]


def comparison_paper(wildcards):
    """Per comparison scene: whether the paper's numbers apply beside it, and why (pipeline.scene.paper_comparison)."""
    return {
        s: paper_comparison(
            scene(s),
            (config["chains"].get(scene(s)["chain"]) or {}).get("angles_deg"),
            os.path.join(workflow.basedir, "data_ref"),
        )
        for s in comparison_scenes()
    }


def _experiment_products(s):
    out = [
        f"results/experiment/{s}.h5",
        f"results/experiment/psd/{s}.h5",
        f"results/experiment/wsl_{s}.csv",
        f"results/experiment/spacetime/{s}.h5",
    ]
    if not ldv_real_folder(s):
        out.append(f"results/experiment/recordings/{s}/manifest.csv")
    return out


def _experiment_gathered():
    return ["results/tables/experiment_vs_simulation.csv"] if comparison_scenes() else []


def fig_cfg():
    return config["figures"]


def fig3_inputs(wildcards):
    s = fig_cfg()["psd_scene"]
    return {
        "psd_sim": f"results/psd/{s}.h5",
        "psd_exp": f"results/experiment/psd/{s}.h5",
        "wsl_sim": f"results/wsl/psd_{s}.csv",
        "wsl_exp": f"results/experiment/wsl_{s}.csv",
        "chain": f"results/chains/{scene(s)['chain']}.csv",
    }


def fig4_inputs(wildcards):
    rows = fig_cfg()["spacetime"]
    return {
        "sim": [f"results/spacetime/{r['scene']}.h5" for r in rows],
        "exp": [f"results/experiment/spacetime/{r['scene']}.h5" for r in rows],
        "wsl": f"results/wsl/psd_{fig_cfg()['psd_scene']}.csv",
    }


def fig_params(wildcards):
    return dict(fig_cfg())


def fig3_params(wildcards):
    return {
        **fig_cfg(),
        "scene": _experiment_scene(fig_cfg()["psd_scene"]),
        "match_rel_distance": config["experiment"]["match_rel_distance"],
    }


def _figures_available():
    """The figures whose chains and scenes this config has (a small user config may have none)."""
    f = fig_cfg()
    out = []
    if f["chain"] in CHAINS:
        out.append("fig1e")
        if f["dimer_chain"] in CHAINS:
            out.append("fig2")
    if f["psd_scene"] in scenes_with("experiment") and f["psd_scene"] in scenes_with("wsl_peaks"):
        out.append("fig3")
        rows = f["spacetime"]
        if rows and all(
            r["scene"] in scenes_with("experiment") and r["scene"] in scenes_with("spacetime") for r in rows
        ):
            out.append("fig4")
    return out
