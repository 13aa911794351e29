"""The checks a schema cannot express: names safe for paths and wildcards, chains and scenes
that exist, angle counts, products against excitations, WSL labels that the chain's eigenmodes
have, windows against durations, the verification studies' scenes, targets on the command line.
Each problem is a sentence with the key, the value and the fix."""
from __future__ import annotations

import re
from typing import Any, Mapping

from ..analysis.wsl import WSLCriteria, pick_wsl_from_modes
from ..integrate.methods import FIXED_STEP_METHODS
from ..physics.chain import build_chain, local_band_edges
from ..physics.linear import eigenmodes
from ..physics.params import Boundary, Material
from ..studies.design import DesignSpec, design_chain
from ..studies.design_fit import design_problems, fit_source, resolve_design
from .resolve import chain_settings, resolve_scene, verification_scene_name

WSL_LABEL = re.compile(r"^WSL[1-9][0-9]*$")


#: names of chains, designs and scenes: they become file names and Snakemake wildcard values
SAFE_NAME = re.compile(r"^[A-Za-z0-9_]+$")


#: products that need a simulation of the scene
SIM_PRODUCTS = {"psd", "wsl_peaks", "spacetime", "experiment", "model_error"}


#: product -> excitation kinds it makes sense for
PRODUCT_EXCITATIONS = {"wsl_peaks": {"chirp"}}


def chain_names(config: Mapping[str, Any]) -> set[str]:
    return set((config.get("chains") or {}).keys()) | set((config.get("designs") or {}).keys())


def name_problems(config: Mapping[str, Any]) -> list[str]:
    """Chain, design and scene names that are unsafe as file names and wildcard values."""
    out = []
    for section in ("chains", "designs", "scenes"):
        for name in (config.get(section) or {}):
            if not SAFE_NAME.match(str(name)):
                fixed = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
                out.append(f"{section}.{name}: the name {str(name)!r} may contain only letters, digits "
                           f"and '_' (it becomes a file name under results/ and a Snakemake wildcard). "
                           f"Fix: rename it, e.g. {fixed!r}.")
    return out


def _wsl_labels(config: Mapping[str, Any], sname: str, cache: dict[Any, list[str]]) -> list[str]:
    """WSL labels among the eigenmodes of scene ``sname``'s chain, as rules chain (or
    design_chain) and wsl_eigen find them: the chain's angles (a designed chain's from its design,
    closed-form inverse of Eq. 2/6 at the chain's settings, milliseconds) with the scene's
    material, F0 and boundary (``scene.chain_for_scene``)."""
    sc = resolve_scene(config, sname)
    name = sc["chain"]
    key = (name, repr(sc["material"]), repr(sc["precompression_N"]), repr(sorted(sc["boundary"].items())),
           repr(sorted(sc["wsl"].items())))
    if key not in cache:
        own = chain_settings(config, name)
        if name in (config.get("chains") or {}):
            angles = config["chains"][name]["angles_deg"]
        else:
            spec = DesignSpec.from_config(name, resolve_design(config["designs"], name))
            angles = design_chain(spec, Material.from_config(own["material"]), float(own["precompression_N"]),
                                  Boundary.from_config(own["boundary"]), own["eccentricity"]).angles_deg
        chain = build_chain(name, angles, Material.from_config(sc["material"]), float(sc["precompression_N"]),
                            Boundary.from_config(sc["boundary"]), sc["eccentricity"])
        peaks = pick_wsl_from_modes(eigenmodes(chain), local_band_edges(chain), WSLCriteria(**sc["wsl"]))
        cache[key] = [p.label for p in peaks]
    return cache[key]


def semantic_problems(config: Mapping[str, Any]) -> list[str]:
    """Checks a schema cannot express: cross-references, counts, names, what the scenes' own
    chains and durations allow (WSL labels from the eigenmodes, PSD windows)."""
    problems: list[str] = name_problems(config)
    chains = config.get("chains") or {}
    designs = config.get("designs") or {}
    scenes_cfg = config.get("scenes") or {}
    for sname, folder in ((config.get("experiment") or {}).get("recordings") or {}).items():
        if sname not in scenes_cfg:
            problems.append(f"experiment.recordings.{sname}: unknown scene {sname!r} (folder {folder!r}); "
                            f"the recordings would be ignored. Known scenes: {sorted(scenes_cfg)}. Fix: "
                            "key the folder by the scene it measures.")
        elif "experiment" not in (scenes_cfg[sname].get("products") or []):
            problems.append(f"experiment.recordings.{sname}: scene {sname!r} does not list the product "
                            f"'experiment' (products: {list(scenes_cfg[sname].get('products') or [])}), so "
                            f"the recordings in {folder!r} would be ignored. Fix: add 'experiment' to "
                            f"scenes.{sname}.products.")
    for name in set(chains) & set(designs):
        problems.append(f"chains.{name} and designs.{name}: a name may be used once. Fix: rename one.")
    problems += design_problems(designs)
    for name, ch in chains.items():
        n = ch.get("n_particles")
        angles = ch.get("angles_deg", [])
        if n is not None and n != len(angles) + 1:
            problems.append(
                f"chains.{name}.angles_deg: {len(angles)} angles for n_particles = {n}; a chain of "
                f"N particles has N-1 contacts. Fix: give {n - 1} angles or set n_particles: "
                f"{len(angles) + 1}.")
    known = sorted(chain_names(config))
    wp_chain = ((config.get("numerics") or {}).get("work_precision") or {}).get("chain")
    if wp_chain is not None and wp_chain not in chains:
        problems.append(f"numerics.work_precision.chain: unknown chain {wp_chain!r}. Known chains: "
                        f"{sorted(chains)}. Fix: name one of them (designed chains are not allowed here).")
    for section in ("work_precision", "stability"):
        vscene = ((config.get("numerics") or {}).get(section) or {}).get("scene")
        if vscene is not None and vscene not in (config.get("scenes") or {}):
            problems.append(f"numerics.{section}.scene: unknown scene {vscene!r}. Known scenes: "
                            f"{sorted(config.get('scenes') or {})}. Fix: name the scene whose chain and drive "
                            f"the {section.replace('_', '-')} study should run on.")
        name = verification_scene_name(config, section)
        exc = ((config.get("scenes") or {}).get(name) or {}).get("excitation") or {}
        if exc.get("kind") == "chirp":  # the study's runs sweep the chirp over their own durations
            taper = float(exc.get("taper_s", 2.0e-4))
            keys = ("duration_s",) if section == "work_precision" else ("duration_s", "stiff_duration_s",
                                                                         "undamped_sweep_s")
            for key in keys:
                value = ((config.get("numerics") or {}).get(section) or {}).get(key)
                if isinstance(value, (int, float)) and value < 2 * taper:
                    problems.append(f"numerics.{section}.{key} = {value!r} is shorter than twice the chirp's taper "
                                    f"(scene {name!r}: taper_s = {taper!r}); the study sweeps the chirp over it. "
                                    f"Fix: make it >= {2 * taper:g} s or shorten the scene's excitation.taper_s.")
        if vscene is None and name is None:
            problems.append(f"numerics.{section}.scene is not set and the config has no scene to run the "
                            f"{section.replace('_', '-')} study on. Fix: add a scene under scenes:.")
    for sname, sc in (config.get("scenes") or {}).items():
        ch = sc.get("chain")
        if ch not in chain_names(config):
            problems.append(f"scenes.{sname}.chain: unknown chain {ch!r}. Known chains: {known}. "
                            "Fix: use one of them or define it under 'chains:'.")
        exc = sc.get("excitation", {})
        kind = exc.get("kind")
        for p in sc.get("products", []):
            need = PRODUCT_EXCITATIONS.get(p)
            if need and kind not in need:
                problems.append(f"scenes.{sname}.products: {p!r} needs excitation.kind in "
                                f"{sorted(need)}, the scene has {kind!r}. Fix: drop {p!r} or use a chirp.")
        fc = exc.get("f_center_hz")
        if kind == "gmsp":
            if fc is None:
                problems.append(f"scenes.{sname}.excitation.f_center_hz is required for kind 'gmsp' "
                                "(a frequency in Hz, or 'WSL1', 'WSL2', ... from the chain's eigenmodes). "
                                "Fix: add e.g. f_center_hz: WSL1.")
            elif isinstance(fc, str) and not WSL_LABEL.match(fc):
                problems.append(f"scenes.{sname}.excitation.f_center_hz: got {fc!r}; must be a number "
                                "in Hz or a label 'WSL<n>'. Fix: e.g. 14000.0 or 'WSL1'.")
            elif not isinstance(fc, str) and not fc > 0:
                problems.append(f"scenes.{sname}.excitation.f_center_hz: got {fc!r}; must be > 0 Hz. "
                                "Fix: give a positive frequency in Hz or a label 'WSL<n>'.")
        solver = {**(config.get("solver") or {}), **(sc.get("solver") or {})}
        if solver.get("method") in FIXED_STEP_METHODS:
            where = "scenes." + sname + ".solver" if "method" in (sc.get("solver") or {}) else "solver"
            if solver.get("fixed_step_s") is None:
                problems.append(f"{where}.method = {solver['method']!r} is a fixed-step symplectic method and "
                                "needs solver.fixed_step_s. Fix: add e.g. fixed_step_s: 2.5e-07 (see "
                                "results/benchmarks/work_precision.csv for its error).")
            if (sc.get("model") or {}).get("damping", True):
                problems.append(f"{where}.method = {solver['method']!r} integrates undamped runs only, but scene "
                                f"{sname!r} is damped. Fix: set scenes.{sname}.model.damping: false, or use "
                                "dop853-numba.")
        dur = sc.get("duration_s")
        end = exc.get("sweep_s") if kind == "chirp" else None
        if end is not None and dur is not None and end > dur:
            problems.append(f"scenes.{sname}.duration_s = {dur!r} is shorter than excitation.sweep_s "
                            f"= {end!r}. Fix: make duration_s >= sweep_s.")
        t0 = {**(config.get("psd") or {}), **(sc.get("psd") or {})}.get("t_start_s")
        if isinstance(t0, (int, float)) and isinstance(dur, (int, float)) and not t0 < dur:
            where = f"scenes.{sname}.psd" if "t_start_s" in (sc.get("psd") or {}) else "psd"
            problems.append(f"{where}.t_start_s = {t0!r} s is not before the end of scene {sname!r} "
                            f"(duration_s = {dur!r} s): its PSD window would be empty. Allowed: "
                            f"0 <= t_start_s < {dur!r}. Fix: lower t_start_s or lengthen duration_s.")
    if not problems:  # WSL labels need a valid chain and scene: after every other check
        cache: dict[Any, list[str]] = {}
        for sname, sc in scenes_cfg.items():
            fc = (sc.get("excitation") or {}).get("f_center_hz")
            if (sc.get("excitation") or {}).get("kind") != "gmsp" or not isinstance(fc, str):
                continue
            if sc.get("chain") in designs and fit_source(designs, sc["chain"]):
                problems.append(f"scenes.{sname}.excitation.f_center_hz: got {fc!r}, but chain {sc['chain']!r} is "
                                f"a fitted design (designs.{fit_source(designs, sc['chain'])}): its angles are known "
                                "only after rule design_fit, so no WSL label can be checked before the run. "
                                "Fix: give the centre frequency in Hz.")
                continue
            try:
                labels = _wsl_labels(config, sname, cache)
            except (ValueError, ArithmeticError) as err:
                problems.append(f"scenes.{sname}.chain: the WSL states of chain {sc.get('chain')!r} cannot be "
                                f"computed ({err}). Fix: check the chain's angles and the material.")
                continue
            if fc not in labels:
                problems.append(f"scenes.{sname}.excitation.f_center_hz: got {fc!r}, but the eigenmodes of "
                                f"chain {sc['chain']!r} (this scene's F0 and boundary) hold "
                                f"{labels or 'no WSL'}. Fix: "
                                + (f"use one of {labels} or a frequency in Hz." if labels else "give the centre frequency in Hz."))
    return problems


#: requested paths that name a scene or a chain (see docs/ARCHITECTURE.md, Outputs)
_SCENE_TARGET = re.compile(r"^(?:\./)?results/(?:sims/full_model|sims|psd|spacetime|experiment)/(?P<n>[^/]+)\.h5$"
                           r"|^(?:\./)?results/(?:wsl/psd_|wsl/eigen_|eigenmodes/|bloch/|model_error/)(?P<m>[^/]+)\.csv$"
                           r"|^(?:\./)?results/scenes/(?P<d>[^/]+)\.done$")


_CHAIN_TARGET = re.compile(r"^(?:\./)?results/(?:chains/|tables/band_edges_|tables/eigenmodes_)(?P<n>[^/]+)\.csv$")


def unknown_target_problems(targets: list[str], config: Mapping[str, Any]) -> list[str]:
    """Requested output paths naming a scene or chain the config does not define (Snakemake
    itself would only say that no rule produces the path)."""
    problems: list[str] = []
    scenes = sorted(config.get("scenes") or {})
    chains = sorted(chain_names(config))
    for t in targets:
        m = _SCENE_TARGET.match(t)
        if m and (m["n"] or m["m"] or m["d"]) not in scenes:
            problems.append(f"target {t}: unknown scene {m['n'] or m['m'] or m['d']!r}. Known scenes: {scenes}. "
                            "Fix: request one of them or define the scene under 'scenes:'.")
        m = _CHAIN_TARGET.match(t)
        if m and m["n"] not in chains:
            problems.append(f"target {t}: unknown chain {m['n']!r}. Known chains: {chains}. "
                            "Fix: request one of them or define the chain under 'chains:'.")
    return problems

