"""The checks a schema cannot express, one function per config section (:data:`SECTION_CHECKS`):
names safe for paths and wildcards, chains and scenes that exist, angle counts, products against
excitations, windows against durations, each study's settings against the chains and scenes it
names, targets on the command line. When they all pass, ``pipeline.validity`` checks what the
physics of each chain and scene allows. Each problem is a sentence with the key, the value and
the fix. This is the only gate: ``python -m granular_wsl.pipeline.config`` and ``snakemake`` run
exactly these checks."""
from __future__ import annotations

import os
import re
from typing import Any, Callable, Mapping

from ..integrate.methods import FIXED_STEP_METHODS
from ..physics.excitation import EXCITATIONS, PULSE_TAIL_FWHM
from ..studies.design_fit import seed_problem
from .design_config import design_problems

from .recordings import RecordingError, recording_files
from .resolve import verification_scene_name
from .validity import validity_problems

WSL_LABEL = re.compile(r"^WSL[1-9][0-9]*$")


#: names of chains, designs and scenes: they become file names and Snakemake wildcard values
SAFE_NAME = re.compile(r"^[A-Za-z0-9_]+$")


#: excitation kinds whose actuator moves (``Excitation.actuated``)
ACTUATED_KINDS = frozenset(k for k, cls in EXCITATIONS.items() if cls.actuated)
#: product -> excitation kinds it makes sense for (a product not named here: every kind). The
#: experiment, the simplified-model error and the BO table scale the actuator's drive; Fig. 5
#: draws a chirp's PSD map or a pulse's space-time map.
PRODUCT_EXCITATIONS = {"wsl_peaks": frozenset({"chirp"}), "fig5": frozenset({"chirp", "gmsp"}),
                       "experiment": ACTUATED_KINDS, "model_error": ACTUATED_KINDS, "bloch": ACTUATED_KINDS}


Check = Callable[[Mapping[str, Any]], list[str]]


def chain_names(config: Mapping[str, Any]) -> set[str]:
    return set((config.get("chains") or {}).keys()) | set((config.get("designs") or {}).keys())


def _scenes(config: Mapping[str, Any]) -> Mapping[str, Any]:
    return config.get("scenes") or {}


def _scenes_with(config: Mapping[str, Any], *products: str, kind: str | None = None) -> list[str]:
    return sorted(n for n, sc in _scenes(config).items()
                  if set(products) <= set(sc.get("products") or [])
                  and (kind is None or (sc.get("excitation") or {}).get("kind") == kind))


# ------------------------------------------------------------------------------ names, chains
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


def chain_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``chains``: a name used once (chains and designs), angle count against n_particles."""
    chains = config.get("chains") or {}
    out = [f"chains.{name} and designs.{name}: a name may be used once. Fix: rename one."
           for name in sorted(set(chains) & set(config.get("designs") or {}))]
    for name, ch in chains.items():
        n = ch.get("n_particles")
        angles = ch.get("angles_deg", [])
        if n is not None and n != len(angles) + 1:
            out.append(f"chains.{name}.angles_deg: {len(angles)} angles for n_particles = {n}; a chain of "
                       f"N particles has N-1 contacts. Fix: give {n - 1} angles or set n_particles: "
                       f"{len(angles) + 1}.")
    return out


def design_section_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``designs`` (``design_config.design_problems``)."""
    return design_problems(config.get("designs") or {})


# ------------------------------------------------------------------------------------ scenes
def scene_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``scenes``: each scene's chain, products, drive, solver and windows."""
    out: list[str] = []
    for sname, sc in _scenes(config).items():
        out += _scene_problems(config, sname, sc)
    return out


def _scene_problems(config: Mapping[str, Any], sname: str, sc: Mapping[str, Any]) -> list[str]:
    out: list[str] = []
    ch = sc.get("chain")
    if ch not in chain_names(config):
        out.append(f"scenes.{sname}.chain: unknown chain {ch!r}. Known chains: {sorted(chain_names(config))}. "
                   "Fix: use one of them or define it under 'chains:'.")
    exc = sc.get("excitation", {})
    kind = exc.get("kind")
    for p in sc.get("products", []):
        need = PRODUCT_EXCITATIONS.get(p)
        if need and kind not in need:
            out.append(f"scenes.{sname}.products: {p!r} needs excitation.kind in "
                       f"{sorted(need)}, the scene has {kind!r}. Fix: drop {p!r} or use a "
                       f"{' or '.join(sorted(need))} excitation.")
    out += _drive_problems(sname, exc, sc.get("duration_s"))
    solver = {**(config.get("solver") or {}), **(sc.get("solver") or {})}
    if solver.get("method") in FIXED_STEP_METHODS:
        where = "scenes." + sname + ".solver" if "method" in (sc.get("solver") or {}) else "solver"
        if solver.get("fixed_step_s") is None:
            out.append(f"{where}.method = {solver['method']!r} is a fixed-step symplectic method and "
                       "needs solver.fixed_step_s. Fix: add e.g. fixed_step_s: 2.5e-07 (see "
                       "results/benchmarks/work_precision.csv for its error).")
        if (sc.get("model") or {}).get("damping", True):
            out.append(f"{where}.method = {solver['method']!r} integrates undamped runs only, but scene "
                       f"{sname!r} is damped. Fix: set scenes.{sname}.model.damping: false, or use "
                       "dop853-numba.")
    dur = sc.get("duration_s")
    t0 = {**(config.get("psd") or {}), **(sc.get("psd") or {})}.get("t_start_s")
    if isinstance(t0, (int, float)) and isinstance(dur, (int, float)) and not t0 < dur:
        where = f"scenes.{sname}.psd" if "t_start_s" in (sc.get("psd") or {}) else "psd"
        out.append(f"{where}.t_start_s = {t0!r} s is not before the end of scene {sname!r} "
                   f"(duration_s = {dur!r} s): its PSD window would be empty. Allowed: "
                   f"0 <= t_start_s < {dur!r}. Fix: lower t_start_s or lengthen duration_s.")
    return out


def _drive_problems(sname: str, exc: Mapping[str, Any], dur: Any) -> list[str]:
    """The drive against itself and the record: a GMSP's centre frequency, the chirp's sweep and
    taper, the pulse inside the record (until ``physics.excitation.GaussianPulse.end_s``, as
    ``integrate.simulate`` checks it)."""
    out: list[str] = []
    key = f"scenes.{sname}.excitation"
    if exc.get("kind") == "chirp":
        sweep, taper = exc.get("sweep_s"), exc.get("taper_s")
        if sweep is not None and dur is not None and sweep > dur:
            out.append(f"scenes.{sname}.duration_s = {dur!r} is shorter than excitation.sweep_s "
                       f"= {sweep!r}. Fix: make duration_s >= sweep_s.")
        if sweep is not None and taper is not None and not 2 * taper <= sweep:
            out.append(f"{key}.taper_s = {taper!r} s: the two raised-cosine ramps of the chirp would overlap "
                       f"(sweep_s = {sweep!r} s). Allowed: 0 <= taper_s <= sweep_s / 2 = {sweep / 2:g} s. Fix: "
                       "shorten taper_s or lengthen sweep_s.")
    if exc.get("kind") == "gmsp":
        fc = exc.get("f_center_hz")
        if fc is None:
            out.append(f"{key}.f_center_hz is required for kind 'gmsp' (a frequency in Hz, or 'WSL1', "
                       "'WSL2', ... from the chain's eigenmodes). Fix: add e.g. f_center_hz: WSL1.")
        elif isinstance(fc, str) and not WSL_LABEL.match(fc):
            out.append(f"{key}.f_center_hz: got {fc!r}; must be a number in Hz or a label 'WSL<n>'. "
                       "Fix: e.g. 14000.0 or 'WSL1'.")
        elif not isinstance(fc, str) and not fc > 0:
            out.append(f"{key}.f_center_hz: got {fc!r}; must be > 0 Hz. "
                       "Fix: give a positive frequency in Hz or a label 'WSL<n>'.")
        fwhm, delay = exc.get("fwhm_s"), exc.get("delay_s")
        if isinstance(fwhm, (int, float)) and isinstance(dur, (int, float)):
            t0 = 2.0 * fwhm if delay is None else float(delay)
            end = t0 + PULSE_TAIL_FWHM * fwhm
            if end > dur * (1 + 1e-12):
                out.append(f"{key}: the pulse (envelope centre {t0:g} s, fwhm_s = {fwhm!r} s) lasts until {end:.4g} s "
                           f"(t0 + {PULSE_TAIL_FWHM:g} FWHM, where its envelope is 1.5e-5 of its peak), but the record ends "
                           f"at scenes.{sname}.duration_s = {dur!r} s: part of the drive would be cut off. Fix: make "
                           f"duration_s >= {end:.4g} s, or shorten fwhm_s" + (" or delay_s." if delay is not None else "."))
    return out


# -------------------------------------------------------------------------------- numerics
def numerics_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``numerics``: the chain and scenes the verification studies run on, their
    durations against the scene's chirp tapers."""
    out: list[str] = []
    chains = config.get("chains") or {}
    numerics = config.get("numerics") or {}
    wp_chain = (numerics.get("work_precision") or {}).get("chain")
    if wp_chain is not None and wp_chain not in chains:
        out.append(f"numerics.work_precision.chain: unknown chain {wp_chain!r}. Known chains: "
                   f"{sorted(chains)}. Fix: name one of them (designed chains are not allowed here).")
    for section in ("work_precision", "stability"):
        vscene = (numerics.get(section) or {}).get("scene")
        if vscene is not None and vscene not in _scenes(config):
            out.append(f"numerics.{section}.scene: unknown scene {vscene!r}. Known scenes: "
                       f"{sorted(_scenes(config))}. Fix: name the scene whose chain and drive "
                       f"the {section.replace('_', '-')} study should run on.")
        name = verification_scene_name(config, section)
        exc = (_scenes(config).get(name) or {}).get("excitation") or {}
        if exc.get("kind") in EXCITATIONS and exc.get("kind") not in ACTUATED_KINDS:
            out.append(f"numerics.{section}.scene = {name!r} has a {exc['kind']!r} excitation, but the "
                       f"{section.replace('_', '-')} study runs the scene's actuator drive (kinds "
                       f"{sorted(ACTUATED_KINDS)}). Fix: name a scene with one of them.")
        if exc.get("kind") == "chirp":  # the study's runs sweep the chirp over their own durations
            taper = float(exc.get("taper_s", 2.0e-4))
            keys = ("duration_s",) if section == "work_precision" else ("duration_s", "stiff_duration_s",
                                                                         "undamped_sweep_s")
            for key in keys:
                value = (numerics.get(section) or {}).get(key)
                if isinstance(value, (int, float)) and value < 2 * taper:
                    out.append(f"numerics.{section}.{key} = {value!r} is shorter than twice the chirp's taper "
                               f"(scene {name!r}: taper_s = {taper!r}); the study sweeps the chirp over it. "
                               f"Fix: make it >= {2 * taper:g} s or shorten the scene's excitation.taper_s.")
        if vscene is None and name is None:
            out.append(f"numerics.{section}.scene is not set and the config has no scene to run the "
                       f"{section.replace('_', '-')} study on. Fix: add a scene under scenes:.")
    return out


# ------------------------------------------------------------------------------ experiment
def experiment_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``experiment``: recordings keyed by a scene with the product, each folder's
    manifest readable (the files it names become inputs of rule experiment), the noise sweep's
    scene."""
    out: list[str] = []
    exp = config.get("experiment") or {}
    scenes = _scenes(config)
    for sname, folder in (exp.get("recordings") or {}).items():
        if sname not in scenes:
            out.append(f"experiment.recordings.{sname}: unknown scene {sname!r} (folder {folder!r}); "
                       f"the recordings would be ignored. Known scenes: {sorted(scenes)}. Fix: "
                       "key the folder by the scene it measures.")
            continue
        if "experiment" not in (scenes[sname].get("products") or []):
            out.append(f"experiment.recordings.{sname}: scene {sname!r} does not list the product "
                       f"'experiment' (products: {list(scenes[sname].get('products') or [])}), so "
                       f"the recordings in {folder!r} would be ignored. Fix: add 'experiment' to "
                       f"scenes.{sname}.products.")
            continue
        try:
            recording_files(os.path.join(folder, "manifest.csv"))
        except RecordingError as err:
            out.append(f"experiment.recordings.{sname}: {err}")
    ns = (exp.get("noise_sweep") or {}).get("scene")
    if ns is not None and ns not in _scenes_with(config, "wsl_peaks"):
        out.append(f"experiment.noise_sweep.scene: got {ns!r}; the noise sweep measures a scene with the product "
                   f"'wsl_peaks' (a chirp). Scenes with it: {_scenes_with(config, 'wsl_peaks')}. Fix: name one of "
                   "them, or null to turn the noise sweep off.")
    return out


# --------------------------------------------------------------------------------- figures
def figures_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``figures``: every chain and scene it names exists and has what its figure needs
    (a name that does not would silently drop the figure)."""
    f = config.get("figures") or {}
    chains = sorted(config.get("chains") or {})
    out: list[str] = []
    off = "or null to leave the figure out"
    for key, fig in (("chain", "Figs. 1e and 2b"), ("dimer_chain", "Fig. 2a")):
        name = f.get(key)
        if name is not None and name not in chains:
            out.append(f"figures.{key}: got {name!r}, not a chain under chains: ({fig} would be left out). Known "
                       f"chains: {chains}. Fix: name one of them, {off}.")
    if f.get("dimer_chain") is not None and f.get("chain") is None:
        out.append(f"figures.dimer_chain: got {f['dimer_chain']!r} but figures.chain is null; Fig. 2 draws both. "
                   "Fix: set figures.chain, or figures.dimer_chain: null.")
    dimer = (config.get("chains") or {}).get(f.get("dimer_chain")) or {}
    angles = [float(a) for a in dimer.get("angles_deg") or []]
    if angles and (len(set(angles[0::2])) != 1 or len(set(angles[1::2])) != 1):
        out.append(f"figures.dimer_chain: chain {f['dimer_chain']!r} is not a uniform dimer (its angles do not "
                   f"alternate between two values: {angles}); Fig. 2a draws the Bloch dispersion of one unit cell. "
                   f"Fix: name a chain of alternating angles, {off}.")
    need = ("wsl_peaks", "experiment")
    ps = f.get("psd_scene")
    if ps is not None and ps not in _scenes_with(config, *need):
        out.append(f"figures.psd_scene: got {ps!r}; Fig. 3 needs a scene with the products {list(need)} "
                   f"(scenes with them: {_scenes_with(config, *need)}). Fix: name one of them, add the products "
                   f"to scenes.{ps}, {off}.")
    for i, row in enumerate(f.get("spacetime") or []):
        s = row.get("scene")
        if s not in _scenes_with(config, "spacetime", "experiment"):
            out.append(f"figures.spacetime[{i}].scene: got {s!r}; Fig. 4 needs a scene with the products "
                       f"['spacetime', 'experiment'] (scenes with them: {_scenes_with(config, 'spacetime', 'experiment')}). "
                       "Fix: name one of them, or drop the row (figures.spacetime: [] leaves Fig. 4 out).")
    if (f.get("spacetime") or []) and ps is None:
        out.append("figures.spacetime: Fig. 4 is drawn with Fig. 3, but figures.psd_scene is null. Fix: set "
                   "figures.psd_scene, or figures.spacetime: [].")
    lo, hi = (list(f.get("f_range_hz") or [0.0, 1.0]) + [None, None])[:2]
    if isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and not lo < hi:
        out.append(f"figures.f_range_hz: got {[lo, hi]}; the lower frequency must be below the upper. "
                   "Fix: e.g. [5000.0, 30000.0].")
    return out


# ---------------------------------------------------------------- sweeps, calibration, claims
def _grid(config: Mapping[str, Any]) -> str:
    return "full" if (config.get("sweeps") or {}).get("full_size") else "default"


def sweeps_problems(config: Mapping[str, Any]) -> list[str]:
    """Sections ``sweeps`` and ``calibration``: the sweeps' chain, the Monte Carlo's sizes,
    half-widths and solver, the calibration's half-width among them."""
    sweeps, grid = config.get("sweeps") or {}, _grid(config)
    chains = config.get("chains") or {}
    ch = sweeps.get("chain")
    if ch is None:
        return []
    if ch not in chains:
        return [f"sweeps.chain: got {ch!r}; not a configured chain. Fix: use one of {sorted(chains)}, "
                "or null to turn the studies off."]
    out: list[str] = []
    at = sweeps["angle_tolerance"]
    amin = min(chains[ch]["angles_deg"])
    for hw in at[grid]["half_widths_deg"]:
        if hw >= amin:
            out.append(f"sweeps.angle_tolerance.{grid}.half_widths_deg: got {hw!r}; must be below the smallest "
                       f"contact angle of chain {ch!r} ({amin} deg), else it crosses 0 (line contact). Fix: lower it.")
    for key, low, fix in (("n_samples", 2, "a standard deviation needs two chains"),
                          ("batch_size", 1, "each job runs at least one chain"),
                          ("nonlinear_every", 0, "0 turns the nonlinear check off")):
        v = at[grid][key]
        if v < low:
            out.append(f"sweeps.angle_tolerance.{grid}.{key}: got {v!r}; must be >= {low} ({fix}). Fix: raise it.")
    m = at["solver"]["method"]
    if m not in ("dop853-numba", "auto"):
        out.append(f"sweeps.angle_tolerance.solver.method: got {m!r}; the Monte Carlo runs its nonlinear chains "
                   "through integrate.simulate_batch, which takes dop853-numba or auto. Fix: use one of those.")
    hw = (config.get("calibration") or {}).get("angle_half_width_deg")
    if hw is not None and hw not in at[grid]["half_widths_deg"]:
        out.append(f"calibration.angle_half_width_deg: got {hw!r}; not in sweeps.angle_tolerance.{grid}."
                   "half_widths_deg. Fix: add it there or pick one of them.")
    return out


def claims_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``claims``: its scene exists, and the sweeps it reads are on."""
    sc = (config.get("claims") or {}).get("scene")
    if sc is not None and sc not in _scenes(config):
        return [f"claims.scene: got {sc!r}; not a configured scene. Fix: use one of {sorted(_scenes(config))}."]
    if sc is not None and (config.get("sweeps") or {}).get("chain") is None:
        return [f"claims.scene: got {sc!r} but sweeps.chain is null; the claim audit reads the sweeps and the "
                "calibration. Fix: set sweeps.chain (e.g. paper) or claims.scene: null."]
    return []


# ------------------------------------------------------------------------------ sensitivity
def sensitivity_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``sensitivity`` (chains and budgets): chains that exist, GMSP scenes on them."""
    sens = config.get("sensitivity") or {}
    scenes = _scenes(config)
    known = sorted(chain_names(config))
    gmsp = [s for s in sorted(scenes) if (scenes[s].get("excitation") or {}).get("kind") == "gmsp"]
    out: list[str] = []
    for ch, settings in sorted((sens.get("chains") or {}).items()):
        if ch not in known:
            out.append(f"sensitivity.chains.{ch}: not a configured chain or design. Fix: use one of {known}.")
        bo = (settings or {}).get("bo_scene")
        if bo is not None and (bo not in gmsp or scenes[bo].get("chain") != ch):
            out.append(f"sensitivity.chains.{ch}.bo_scene: got {bo!r}; must be a GMSP scene on chain "
                       f"{ch!r}. Fix: pick one of {[s for s in gmsp if scenes[s].get('chain') == ch]} or null.")
    for sc in sorted(sens.get("budgets") or {}):
        if sc not in gmsp:
            out.append(f"sensitivity.budgets.{sc}: not a GMSP scene (the pulse defines the BO pair). "
                       f"Fix: use one of {gmsp}.")
    return out


def robust_design_problems(config: Mapping[str, Any]) -> list[str]:
    """Section ``sensitivity.robust_design``: families that are searched designs with a claim,
    two different seeds."""
    robust = (config.get("sensitivity") or {}).get("robust_design") or {}
    families = list(robust.get("families") or [])
    designs = config.get("designs") or {}
    searched = sorted(d for d in designs if "search" in designs[d])
    out: list[str] = []
    for fam in families:
        if fam not in searched:
            out.append(f"sensitivity.robust_design.families: {fam!r} is not a design with a search block. "
                       f"Fix: use one of {searched}.")
        elif not designs[fam].get("paper_claim"):
            out.append(f"sensitivity.robust_design.families: design {fam!r} has no paper_claim (the claim "
                       f"the robust design must meet). Fix: add designs.{fam}.paper_claim or drop it.")
    problem = seed_problem(robust.get("seed", 0), robust.get("screen_seed", 1)) if families else None
    if problem:
        out.append(f"sensitivity.robust_design: {problem}")
    return out


#: every section's check, in the order their problems are listed
SECTION_CHECKS: tuple[Check, ...] = (
    name_problems, chain_problems, design_section_problems, scene_problems, numerics_problems,
    experiment_problems, figures_problems, sweeps_problems, claims_problems, sensitivity_problems,
    robust_design_problems,
)


def semantic_problems(config: Mapping[str, Any]) -> list[str]:
    """Every problem a schema cannot see: the section checks (:data:`SECTION_CHECKS`), then, when
    they all pass, what the physics of each chain and scene allows (``validity.validity_problems``:
    Hertz validity, reachable drives, sampling, memory, routing, WSL labels)."""
    problems = [p for check in SECTION_CHECKS for p in check(config)]
    return problems or validity_problems(config)


# -------------------------------------------------------------------------- command line targets
#: requested paths that name a scene or a chain (see docs/ARCHITECTURE.md, Outputs)
_SCENE_TARGET = re.compile(r"^(?:\./)?results/(?:sims/full_model|sims|psd|spacetime|experiment)/(?P<n>[^/]+)\.h5$"
                           r"|^(?:\./)?results/(?:wsl/psd_|wsl/eigen_|eigenmodes/|bloch/|model_error/)(?P<m>[^/]+)\.csv$"
                           r"|^(?:\./)?results/scenes/(?P<d>[^/]+)\.done$")


_CHAIN_TARGET = re.compile(r"^(?:\./)?results/(?:chains/|tables/band_edges_|tables/eigenmodes_)(?P<n>[^/]+)\.csv$")


def unknown_target_problems(targets: list[str], config: Mapping[str, Any]) -> list[str]:
    """Requested output paths naming a scene or chain the config does not define (Snakemake
    itself would only say that no rule produces the path)."""
    problems: list[str] = []
    scenes = sorted(_scenes(config))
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


__all__ = ["SECTION_CHECKS", "chain_names", "chain_problems", "claims_problems",
           "design_section_problems", "experiment_problems", "figures_problems", "name_problems", "numerics_problems",
           "robust_design_problems", "scene_problems", "semantic_problems", "sensitivity_problems",
           "sweeps_problems", "unknown_target_problems"]
