# Shared by every stage: validation, registries of targets and scene products, getters.
import os
import re
import sys

from granular_wsl.pipeline.config import (
    exit_on_config_error,
    gate,
    is_simplified,
    resolve_scene,
    verification_scene_name,
)
from granular_wsl.pipeline.closure import modules_fingerprint, script_fingerprints
from granular_wsl.pipeline.resolve import chain_settings
from granular_wsl.pipeline.validity import chain_lengths

# The one gate (pipeline.config.gate, which `python -m granular_wsl.pipeline.config` runs too),
# before any job: the --configfile overlays' merge (Snakemake has merged them already; each
# scene an overlay redefines is noted), the config's schema and semantic checks (defaults filled
# in), and the command line's targets naming unknown scenes or chains. A refusal prints the
# message and stops Snakemake (exit status 1).
exit_on_config_error(
    gate,
    config,
    base="config.yaml",
    overlays=workflow.overwrite_configfiles,
    schema=os.path.join(workflow.basedir, "workflow", "schemas", "config.schema.yaml"),
    targets=sys.argv[1:],
)

# Every job runs the DOP853 kernels specialised for the config's chain lengths (2-3x faster than the
# generic kernel, the same numbers bit for bit; 30-40 s of compilation once per length and machine,
# which the compile_kernels jobs pay first): the jobs inherit the variable, unless it is set.
os.environ.setdefault("GRANULAR_WSL_SPECIALISE_N", ",".join(str(n) for n in chain_lengths(config)))

# The code fingerprint of each workflow script: the script and every package module it imports,
# directly or through others (its import closure, pipeline.provenance). Passed as the first param
# of every rule (code=CODE["<script>"]), so Snakemake's params rerun trigger reruns exactly the
# jobs whose code changed: an edit of studies/tolerance.py reruns the tolerance budgets only.
CODE = script_fingerprints(os.path.join(workflow.basedir, "workflow", "scripts"))
# The kernel warm-up's code is what its jobs compile: the integrators behind the front door
# (integrate.ivp and its closure), which the closure of every job that integrates contains. So
# compile_kernels reruns exactly when all of them do, never on its own (see integrate.smk).
CODE["compile_kernels"] = modules_fingerprint(["granular_wsl.integrate.ivp"])

SCENES = sorted(config["scenes"])
CHAINS = sorted(config["chains"])
DESIGNS = sorted(config.get("designs") or {})


def _one_of(names):
    """A wildcard regex matching exactly these names (escaped: a name is text, not a pattern)."""
    return "|".join(re.escape(n) for n in names) or "(?!)"


wildcard_constraints:
    scene=_one_of(SCENES),
    chain=_one_of(CHAINS + DESIGNS),


# Each chain's and scene's settings resolved once (pipeline.resolve: global settings, then the
# chain's own, then the scene's); getters share them.
_CHAIN_SETTINGS = {c: chain_settings(config, c) for c in CHAINS + DESIGNS}
_RESOLVED = {s: resolve_scene(config, s) for s in SCENES}


def scene(name):
    """The resolved scene (read-only)."""
    return _RESOLVED[name]


def scenes_with(product):
    return [s for s in SCENES if product in scene(s)["products"]]


def job_scene(name):
    """The resolved scene as a job parameter: without what no job of the scene reads (its list of
    products, its paper_ref, which only the gathered WSL table reads), so that adding a product
    reruns no simulation."""
    return {k: v for k, v in scene(name).items() if k not in ("products", "paper_ref")}


def scene_params(wildcards):
    return job_scene(wildcards.scene)


def eigen_params(wildcards):
    """What a scene's eigenmodes and eigen WSLs depend on: its chain's settings and WSL criteria."""
    sc = scene(wildcards.scene)
    return {
        k: sc[k]
        for k in ("scene", "chain", "material", "chain_material", "precompression_N", "boundary", "eccentricity", "wsl")
    }


def scene_physics(name):
    """A scene's chain, material, F0 and boundary (what the gathered tables record per scene)."""
    return {k: scene(name)[k] for k in ("scene", "chain", "material", "precompression_N", "boundary")}


def chain_setting(key):
    """Getter of one of the settings a chain is built with (pipeline.resolve.chain_settings:
    material, precompression_N, boundary, eccentricity), for rules with a {chain} wildcard."""
    return lambda wildcards: _CHAIN_SETTINGS[wildcards.chain][key]


def chain_of(name):
    """The settings chain (or design) ``name`` is built with."""
    return _CHAIN_SETTINGS[name]


def scene_chain_csv(wildcards):
    return f"results/chains/{scene(wildcards.scene)['chain']}.csv"


def sim_params(wildcards):
    """The scene as the parameter of its simulation: without its PSD settings, and without its WSL
    criteria unless its pulse is centred at a 'WSL<n>' label (found among its eigenmodes)."""
    sc = job_scene(wildcards.scene)
    drop = {"psd"} | (set() if isinstance(sc["excitation"].get("f_center_hz"), str) else {"wsl"})
    return {k: v for k, v in sc.items() if k not in drop}


def scene_full_tau(wildcards):
    """Damping time of the full model for a scene (its override or the global value)."""
    return config["scenes"][wildcards.scene].get("damping_tau_s", config["damping_tau_s"])


# Targets requested by the default target `all`: each stage file appends its own.
ALL_TARGETS = []
# product name -> function(scene) -> the scene's own outputs of that product (what
# results/scenes/<scene>.done requests); each stage file registers its products.
PRODUCTS = {}
# product name -> function() -> the tables or figures gathering every scene with that product
# (requested by `all`, never by a scene's own target).
GATHERED = {}


def scene_products(name):
    """Every output of scene ``name``'s products, and nothing gathered from other scenes."""
    out = []
    for p in scene(name)["products"]:
        if p not in PRODUCTS:
            raise ValueError(f"scenes.{name}.products: no rule provides product {p!r}")
        out.extend(PRODUCTS[p](name))
    return sorted(set(out))


def scene_targets():
    """What `all` requests for the scenes: every scene's products and the gathered outputs."""
    out = [f for s in SCENES for f in scene_products(s)]
    for p in sorted({p for s in SCENES for p in scene(s)["products"]}):
        out.extend(GATHERED.get(p, lambda: [])())
    return sorted(set(out))
