# Shared by every stage: validation, registries of targets and scene products, getters.
import os
import sys

from granular_wsl.config import ConfigError, is_simplified, resolve_scene, validate_config

try:
    validate_config(config, os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"))
except ConfigError as err:  # stop before any job runs, with the message only
    sys.exit(f"granular-wsl: {err}")

SCENES = sorted(config["scenes"])
CHAINS = sorted(config["chains"])
DESIGNS = sorted(config.get("designs") or {})


wildcard_constraints:
    scene="|".join(SCENES) or "(?!)",
    chain="|".join(CHAINS + DESIGNS) or "(?!)",


def scene(name):
    """The resolved scene (global settings merged with the scene's own)."""
    return resolve_scene(config, name)


def scenes_with(product):
    return [s for s in SCENES if product in scene(s)["products"]]


def scene_params(wildcards):
    return scene(wildcards.scene)


def scene_chain_csv(wildcards):
    return f"results/chains/{scene(wildcards.scene)['chain']}.csv"


def scene_full_tau(wildcards):
    """Damping time of the full model for a scene (its override or the global value)."""
    return config["scenes"][wildcards.scene].get("damping_tau_s", config["damping_tau_s"])


# Targets requested by `rule all`: each stage file appends its own.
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
