# Getters of the Fig. 5 stage (studies_design.smk): designs, their fits, bloch and fig5 scenes.
from granular_wsl.pipeline.design_config import fit_source, fitted_keys, resolve_design, search_source


def job_settings(design):
    """A design's settings as a job parameter: without its description, which is text for people
    (no output carries it), so that editing a description reruns no job."""
    return {k: v for k, v in design.items() if k != "description"}


def design_settings(wildcards):
    """Config settings of one design (based_on parents merged; fitted keys come from its fit file)."""
    return job_settings(resolve_design(config["designs"], wildcards.chain))


def _fit_file(design):
    return f"results/tables/design_fit_{design}.csv"


def design_fit_input(wildcards):
    """design_chain input: the fit file giving the design's searched keys (none for a design by hand)."""
    src = fit_source(config["designs"], wildcards.chain)
    return {"fit": _fit_file(src)} if src else {}


def design_fit_inputs(wildcards):
    """design_fit inputs: the search table the fitted design selects from (its own or its parent's)
    and, when it holds keys at its parent's fit (select.hold), that fit."""
    d = config["designs"]
    out = {"table": f"results/tables/design_search_{search_source(d, wildcards.chain)}.csv"}
    if (d[wildcards.chain].get("select") or {}).get("hold"):
        out["parent_fit"] = _fit_file(fit_source(d, d[wildcards.chain]["based_on"]))
    return out


def design_fit_plan(wildcards):
    """design_fit params: the search it selects from and the keys it fits."""
    return {
        "search_design": search_source(config["designs"], wildcards.chain),
        "fitted_keys": list(fitted_keys(config["designs"], wildcards.chain)),
    }


def bloch_scenes():
    """Scenes with product 'bloch': one row each in results/tables/bloch_oscillations.csv."""
    return scenes_with("bloch")


def bloch_scene_params(wildcards):
    """The resolved scene with its analysis settings (scenes.<s>.bloch)."""
    return {**job_scene(wildcards.scene), "bloch": config["scenes"][wildcards.scene]["bloch"]}


def bloch_design(wildcards):
    """Config settings of the scene's chain when it is a design ({} otherwise)."""
    c = scene(wildcards.scene)["chain"]
    return job_settings(resolve_design(config["designs"], c)) if c in DESIGNS else {}


def bloch_fit_file(wildcards):
    """The fit file of the scene's chain when it is a fitted design: {"fit": path}."""
    c = scene(wildcards.scene)["chain"]
    src = fit_source(config["designs"], c) if c in DESIGNS else None
    return {"fit": _fit_file(src)} if src else {}


def fig5_scenes(kind):
    """Scenes with product 'fig5' and excitation kind (chirp: PSD panels, gmsp: space-time)."""
    return [s for s in scenes_with("fig5") if scene(s)["excitation"]["kind"] == kind]


def fig5_provenance(wildcards):
    """What Fig. 5 draws: its scenes and the designs they run on."""
    chains = {scene(s)["chain"] for s in scenes_with("fig5")}
    return {
        "designs": {d: job_settings(resolve_design(config["designs"], d)) for d in sorted(chains) if d in DESIGNS},
        "scenes": {s: job_scene(s) for s in scenes_with("fig5")},
    }


DESIGNS_SEARCHED = [d for d in DESIGNS if "search" in config["designs"][d]]
#: designs whose searched keys come from their own fit file (a search: or select: block)
DESIGNS_FITTED = [d for d in DESIGNS if fit_source(config["designs"], d) == d]
