"""Chains and scenes resolved from the configuration: a chain's material, F0 and boundary (the
global settings merged with the chain's own, ``chains.<name>``), a scene's settings (its chain's
merged with the scene's own overrides: everything its rules need), and which scene the
verification studies run on."""
from __future__ import annotations

import copy
from typing import Any, Mapping


class ConfigError(ValueError):
    """The configuration is invalid; the message says where, what and how to fix it."""



def _merge(base: Mapping[str, Any], over: Mapping[str, Any] | None) -> dict[str, Any]:
    out = copy.deepcopy(dict(base))
    for k, v in (over or {}).items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), Mapping) else copy.deepcopy(v)
    return out


def verification_scene_name(config: Mapping[str, Any], section: str) -> str | None:
    """The scene the verification study ``numerics.<section>`` runs on: the one it names, else the
    scene ``chirp``, else the first chirp scene (by name), else the first scene; None if the
    config has no scene."""
    scenes = config.get("scenes") or {}
    named = ((config.get("numerics") or {}).get(section) or {}).get("scene")
    if named is not None:
        return named
    if "chirp" in scenes:
        return "chirp"
    chirps = [n for n, sc in sorted(scenes.items()) if (sc.get("excitation") or {}).get("kind") == "chirp"]
    return (chirps or sorted(scenes) or [None])[0]


def chain_settings(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    """What chain (or design) ``name`` is built with besides its angles: its material, F0 and
    boundary (the global ``material``, ``precompression_N`` and ``boundary`` with the chain's own
    ``chains.<name>.material`` / ``precompression_N`` / ``boundary`` merged over them; a design
    takes the global ones) and the contact law's eccentricity model."""
    own = (config.get("chains") or {}).get(name) or {}
    return {"material": _merge(config["material"], own.get("material")),
            "precompression_N": own.get("precompression_N", config["precompression_N"]),
            "boundary": _merge(config["boundary"], own.get("boundary")),
            "eccentricity": (config.get("contact_law") or {}).get("eccentricity", "approx")}


def resolve_scene(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Everything a scene's rules need: its chain's settings (:func:`chain_settings`) and the
    global ones, with the scene's own overrides merged over them. ``chain_material`` is the material
    its chain's table was built with (``pipeline.scene.chain_for_scene`` recomputes beta when the
    scene's own differs)."""
    scenes = config.get("scenes") or {}
    if name not in scenes:
        raise ConfigError(f"unknown scene {name!r}; known scenes: {sorted(scenes)}")
    sc = scenes[name]
    chain = chain_settings(config, sc["chain"])
    model = sc.get("model", {})
    tau = sc.get("damping_tau_s", config["damping_tau_s"])
    products = list(sc.get("products", []))
    simplified = model.get("contact", "hertz") != "hertz" or not model.get("damping", True)
    if simplified and "model_error" not in products:  # a simplified model reports its cost
        products.append("model_error")
    return {
        "scene": name,
        "chain": sc["chain"],
        "excitation": copy.deepcopy(sc["excitation"]),
        "duration_s": sc["duration_s"],
        "products": products,
        "model": {"contact": model.get("contact", "hertz"),
                  "damping_tau_s": tau if model.get("damping", True) else None},
        "material": _merge(chain["material"], sc.get("material")),
        "chain_material": chain["material"],
        "precompression_N": sc.get("precompression_N", chain["precompression_N"]),
        "boundary": _merge(chain["boundary"], sc.get("boundary")),
        "eccentricity": chain["eccentricity"],
        "solver": _merge(config["solver"], sc.get("solver")),
        "psd": _merge(config["psd"], sc.get("psd")),
        "wsl": _merge(config["wsl"], sc.get("wsl")),
        "paper_ref": sc.get("paper_ref"),
    }


def is_simplified(scene: Mapping[str, Any]) -> bool:
    """True when a resolved scene drops part of Eq. (4) (linear contacts or no damping)."""
    return scene["model"]["contact"] != "hertz" or scene["model"]["damping_tau_s"] is None

