# Shared by every stage: validation, registries of targets and scene products, getters.
import os
import sys

from granular_wsl.pipeline.config import (ConfigError, is_simplified, resolve_scene, unknown_target_problems, validate_config,
                                          verification_scene_name)
from granular_wsl.pipeline.provenance import LAYERS, code_fingerprint

try:
    validate_config(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))
except ConfigError as err:  # stop before any job runs, with the message only
    sys.exit(f"granular-wsl: {err}")

# The code fingerprint of each layer of the package (the layer, those below it and pipeline/),
# passed as a param to every job so that Snakemake's params rerun trigger reruns exactly the jobs
# whose code changed: an edit of plotting/ reruns figures, not simulations.
CODE = {layer: code_fingerprint(layer=layer) for layer in LAYERS}

SCENES = sorted(config["scenes"])
CHAINS = sorted(config["chains"])
DESIGNS = sorted(config.get("designs") or {})

# A requested path naming an unknown scene or chain: say which and what exists (Snakemake
# itself reports only a missing producer). Targets come from the command line.
_target_problems = unknown_target_problems(sys.argv[1:], config)
if _target_problems:
    sys.exit("granular-wsl: " + "\n".join(_target_problems))


wildcard_constraints:
    scene="|".join(SCENES) or "(?!)",
    chain="|".join(CHAINS + DESIGNS) or "(?!)",


# Each scene resolved once (global settings merged with the scene's own); getters share it.
_RESOLVED = {s: resolve_scene(config, s) for s in SCENES}


def scene(name):
    """The resolved scene (read-only: rules receive it as params)."""
    return _RESOLVED[name]


def scenes_with(product):
    return [s for s in SCENES if product in scene(s)["products"]]


def scene_params(wildcards):
    return scene(wildcards.scene)


def scene_chain_csv(wildcards):
    return f"results/chains/{scene(wildcards.scene)['chain']}.csv"


def needs_wsl_table(wildcards):
    """simulate input: the eigen WSL table when the scene's GMSP is centred at a 'WSL<n>' label."""
    fc = config["scenes"][wildcards.scene]["excitation"].get("f_center_hz")
    return {"wsl": f"results/wsl/eigen_{wildcards.scene}.csv"} if isinstance(fc, str) else {}


def scene_full_tau(wildcards):
    """Damping time of the full model for a scene (its override or the global value)."""
    return config["scenes"][wildcards.scene].get("damping_tau_s", config["damping_tau_s"])


# Targets requested by the default target `all`: each stage file appends its own.
ALL_TARGETS = []
# product name -> function(scene) -> list of paths; each stage file registers its products.
PRODUCTS = {}


def scene_targets():
    out = []
    for s in SCENES:
        for p in scene(s)["products"]:
            if p not in PRODUCTS:
                raise ValueError(f"scenes.{s}.products: no rule provides product {p!r}")
            out.extend(PRODUCTS[p](s))
    return sorted(set(out))
