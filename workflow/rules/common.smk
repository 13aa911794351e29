# Shared by every stage: validation, registries of targets and scene products, getters.
import os
import re
import sys

from granular_wsl.pipeline.config import (ConfigError, is_simplified, merge_files, resolve_scene, unknown_target_problems,
                                          validate_config, verification_scene_name)
from granular_wsl.pipeline.provenance import LAYERS, code_fingerprint

# --configfile overlays (Snakemake has merged them already): say which overlay redefines which
# scene key, and refuse a merge that mixes two excitation kinds in one scene.
try:
    _overlays = [str(f) for f in (workflow.overwrite_configfiles or [])]
    if _overlays and os.path.isfile("config.yaml"):
        for _note in merge_files(_overlays, "config.yaml")[1]:
            print(f"granular-wsl: {_note}", file=sys.stderr)
except ConfigError as err:
    sys.exit(f"granular-wsl: {err}")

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


def _one_of(names):
    """A wildcard regex matching exactly these names (escaped: a name is text, not a pattern)."""
    return "|".join(re.escape(n) for n in names) or "(?!)"


wildcard_constraints:
    scene=_one_of(SCENES),
    chain=_one_of(CHAINS + DESIGNS),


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


def check_report_inputs(targets):
    """`snakemake --report` on a partial run: stop with one message listing every missing output
    of the default target and the command that builds them (Snakemake stops at the first)."""
    args = sys.argv[1:]
    if not any(a == "--report" or a.startswith("--report=") for a in args):
        return
    if any(a.startswith(("results/", "./results/")) for a in args):
        return  # explicit targets: Snakemake checks their own inputs
    missing = [t for t in sorted(set(targets)) if not os.path.exists(t)]
    if missing:
        sys.exit(f"granular-wsl: the report needs the outputs of a complete run; {len(missing)} file"
                 f"{'s are' if len(missing) > 1 else ' is'} missing:\n" + "\n".join(f"  - {m}" for m in missing)
                 + "\nFix: build them with `snakemake --cores 2` (with the same --configfile/--config "
                 "options), then run `snakemake --report report.html` again.")
