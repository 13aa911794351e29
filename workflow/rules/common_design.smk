# Getters of the Fig. 5 stage (design.smk): designs, bloch and fig5 scenes.
from granular_wsl.studies.design import resolve_design


def design_settings(wildcards):
    """Resolved settings of one design (based_on parents merged)."""
    return resolve_design(config["designs"], wildcards.chain)


def bloch_scenes():
    """Scenes with product 'bloch': one row each in results/tables/bloch_oscillations.csv."""
    return scenes_with("bloch")


def bloch_scene_params(wildcards):
    """Resolved bloch scenes with their analysis settings (scenes.<s>.bloch)."""
    return {s: {**scene(s), "bloch": config["scenes"][s]["bloch"]} for s in bloch_scenes()}


def bloch_designs(wildcards):
    """Resolved designs of the bloch scenes' chains (those that are designs)."""
    return {scene(s)["chain"]: resolve_design(config["designs"], scene(s)["chain"])
            for s in bloch_scenes() if scene(s)["chain"] in DESIGNS}


def fig5_scenes(kind):
    """Scenes with product 'fig5' and excitation kind (chirp: PSD panels, gmsp: space-time)."""
    return [s for s in scenes_with("fig5") if scene(s)["excitation"]["kind"] == kind]


def fig5_provenance(wildcards):
    return {"designs": config["designs"], "scenes": {s: scene(s) for s in scenes_with("fig5")}}


DESIGNS_SEARCHED = [d for d in DESIGNS if "search" in config["designs"][d]]
