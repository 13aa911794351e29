"""Configuration: schema validation with human-readable errors, defaults, semantic checks,
and resolution of a scene into everything its rules need.

The schema lives in ``workflow/schemas/config.schema.yaml``; a property written as
``{$ref: other.schema.yaml}`` is replaced by that file (per-section schemas). Defaults in the
schema are filled into the config. Every error names the key, the value and what is allowed.
"""
from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any, Mapping, MutableMapping

import jsonschema
import yaml

from ..analysis.wsl import WSLCriteria, pick_wsl_from_modes
from ..integrate.methods import FIXED_STEP_METHODS
from ..physics.chain import build_chain, chain_from_table, local_band_edges
from ..physics.linear import eigenmodes
from ..physics.params import Boundary, Material
from ..studies.design import DesignSpec, design_chain, resolve_design

WSL_LABEL = re.compile(r"^WSL[1-9][0-9]*$")
#: names of chains, designs and scenes: they become file names and Snakemake wildcard values
SAFE_NAME = re.compile(r"^[A-Za-z0-9_]+$")


class ConfigError(ValueError):
    """The configuration is invalid; the message says where, what and how to fix it."""


# ------------------------------------------------------------------------------ YAML syntax
def check_yaml_file(path: str | Path) -> None:
    """Raise ConfigError naming the line and column where ``path`` stops being valid YAML
    (Snakemake's own message for a malformed config file gives neither). Missing file: no-op."""
    path = Path(path)
    if not path.is_file():
        return
    try:
        with open(path, encoding="utf-8") as f:
            yaml.safe_load(f)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "an unknown place"
        raise ConfigError(f"{path} is not valid YAML at {where}: {err.problem or err.context}. Fix: "
                          "indent with spaces (no tabs), close every bracket and quote, and put a "
                          "space after each ':'.") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path} is not valid YAML: {err}. Fix: correct the syntax.") from None


# ---------------------------------------------------------------------------------- schema
def load_schema(path: str | Path) -> dict[str, Any]:
    """Load a YAML schema and inline file references ``$ref: <file>.yaml`` (relative)."""
    path = Path(path)
    with open(path) as f:
        schema = yaml.safe_load(f)
    return _inline_refs(schema, path.parent)


_SCHEMAS: dict[Any, dict[str, Any]] = {}


def _schema(path: str | Path) -> dict[str, Any]:
    """:func:`load_schema`, parsed once per state of the schema folder (file names and mtimes)."""
    path = Path(path).resolve()
    key = (str(path), tuple(sorted((f.name, f.stat().st_mtime_ns) for f in path.parent.glob("*.y*ml"))))
    if key not in _SCHEMAS:
        _SCHEMAS[key] = load_schema(path)
    return copy.deepcopy(_SCHEMAS[key])


def _inline_refs(node: Any, base: Path) -> Any:
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.endswith((".yaml", ".yml")):
            return load_schema(base / ref)
        return {k: _inline_refs(v, base) for k, v in node.items()}
    if isinstance(node, list):
        return [_inline_refs(v, base) for v in node]
    return node


def _with_defaults(cls: type) -> type:
    validate_props = cls.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):  # type: ignore[no-untyped-def]
        if isinstance(instance, dict):
            for prop, sub in properties.items():
                if isinstance(sub, dict) and "default" in sub and prop not in instance:
                    instance[prop] = copy.deepcopy(sub["default"])
        yield from validate_props(validator, properties, instance, schema)

    return jsonschema.validators.extend(cls, {"properties": set_defaults})


_DefaultingValidator = _with_defaults(jsonschema.Draft202012Validator)


def _where(path: Any) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(top level)"


def _explain(err: jsonschema.ValidationError) -> str:
    where = _where(err.absolute_path)
    v = err.validator
    inst = err.instance
    sch = err.schema if isinstance(err.schema, dict) else {}
    hint = sch.get("description", "")
    if v == "additionalProperties":
        allowed = sorted((err.schema.get("properties") or {}).keys())  # type: ignore[union-attr]
        extra = sorted(set(inst) - set(allowed)) if isinstance(inst, dict) else []
        msg = (f"unknown key(s) {extra} in {where}. Allowed keys: {allowed}. "
               "Fix: correct the spelling or remove the key.")
        return msg
    if v == "required":
        m = re.match(r"'(.+)' is a required property", err.message)
        if m:
            key = m.group(1)
            desc = ((sch.get("properties") or {}).get(key) or {}).get("description", "")
            full = f"{where}.{key}" if err.absolute_path else key
            return f"{full}: missing (required in {where}). Fix: add it. {desc}".strip()
        return f"{where}: {err.message}. Fix: add it (see the schema description)."
    if v == "type":
        typ = err.validator_value
        return (f"{where}: got {inst!r} ({type(inst).__name__}); must be of type {typ}. "
                f"{_type_fix(typ, inst)}")
    if v in ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum"):
        op = {"minimum": ">=", "maximum": "<=", "exclusiveMinimum": ">", "exclusiveMaximum": "<"}[v]
        return f"{where}: got {inst!r}; must be {op} {err.validator_value}. {hint}".strip()
    if v == "enum":
        return f"{where}: got {inst!r}; allowed values: {err.validator_value}. Fix: use one of them."
    if v in ("minItems", "maxItems"):
        n = err.validator_value
        items = f"{n} item{'' if n == 1 else 's'}"
        need, fix = (f"needs at least {items}", f"give at least {items}") if v == "minItems" else \
            (f"allows at most {items}", f"keep at most {items}")
        return f"{where}: got {inst!r} ({len(inst)} item{'' if len(inst) == 1 else 's'}); {need}. Fix: {fix}. {hint}".strip()
    if v in ("minProperties", "maxProperties"):
        keys = sorted((sch.get("properties") or {}).keys())
        n = err.validator_value
        entries = f"{n} entr{'y' if n == 1 else 'ies'}"
        if v == "minProperties":
            need, fix = f"needs at least {entries}", f"add at least {entries}."
        else:
            need, fix = f"allows at most {entries}", f"keep at most {entries}."
        choice = f" out of {keys}" if keys else ""
        return f"{where}: got {inst!r}; {need}{choice}. Fix: {hint or fix}"
    return f"{where}: got {inst!r}: {err.message}. {hint}".strip()


def _type_fix(typ: Any, inst: Any) -> str:
    """How to write a value of JSON-schema type ``typ`` (the fix part of a type error)."""
    types = typ if isinstance(typ, list) else [typ]
    if "boolean" in types and isinstance(inst, str) and inst.lower() in ("true", "false", "yes", "no"):
        return ("Fix: a YAML file reads true/false as a boolean, but Snakemake's --config passes values "
                "inside {...} as text: put the setting in a --configfile overlay instead (e.g. "
                "snakemake --configfile workflow/config/sweeps_full_size.yaml), or in config.yaml.")
    if any(t in ("number", "integer") for t in types) and isinstance(inst, str):
        try:
            float(inst)
        except ValueError:
            if "number" not in types:
                return "Fix: write a whole number without text, e.g. 5."
            return "Fix: write a plain number in SI units (no unit text), e.g. 0.003 for 3 ms."
        return ("Fix: YAML reads e.g. 72e9 as a string; write 7.2e+10 (with a dot and a "
                "signed exponent).")
    fixes = {"number": "write a number in SI units, e.g. 7.2e+10", "integer": "write a whole number, e.g. 5",
             "string": "write text (quote it if YAML would read it as something else)",
             "boolean": "write true or false", "array": "write a list, e.g. [90, 40]",
             "object": "write a mapping of 'key: value' entries", "null": "write null"}
    return "Fix: " + " or ".join(fixes.get(t, t) for t in types) + "."


def validate_config(config: MutableMapping[str, Any], schema_path: str | Path) -> MutableMapping[str, Any]:
    """Validate ``config`` in place (defaults filled) and run the semantic checks.

    Raises ConfigError listing every problem found (each once).
    """
    schema = _schema(schema_path)
    validator = _DefaultingValidator(schema)
    unique = {(tuple(map(str, e.absolute_path)), e.validator): e  # an override error twice: keep one
              for e in list(validator.iter_errors(config)) + _override_errors(config, schema)}
    errors = sorted(unique.values(), key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        raise ConfigError(_format(list(dict.fromkeys(_explain(e) for e in _leaf_errors(errors)))))
    problems = semantic_problems(config)
    if problems:
        raise ConfigError(_format(problems))
    return config


def _override_errors(config: Mapping[str, Any], schema: Mapping[str, Any]) -> list[jsonschema.ValidationError]:
    """A scene's ``psd:`` / ``wsl:`` / ``solver:`` overrides checked against the global section's
    schema (unknown keys, types, ranges, solver names); the scene schema checks less."""
    out: list[jsonschema.ValidationError] = []
    props = schema.get("properties") or {}
    scenes = config.get("scenes")
    for sname, sc in (scenes.items() if isinstance(scenes, Mapping) else []):
        for sec in ("psd", "wsl", "solver"):
            sub, over = props.get(sec), sc.get(sec) if isinstance(sc, Mapping) else None
            if isinstance(sub, Mapping) and isinstance(over, Mapping):
                for e in jsonschema.Draft202012Validator(sub).iter_errors(over):
                    e.path.extendleft(reversed(["scenes", sname, sec]))
                    out.append(e)
    return out


def _leaf_errors(errors: list[jsonschema.ValidationError]) -> list[jsonschema.ValidationError]:
    out = []
    for e in errors:
        if e.context:  # oneOf/anyOf: report the branch that went deepest
            best = jsonschema.exceptions.best_match(e.context)
            out.append(best if best is not None else e)
        else:
            out.append(e)
    return out


def _format(lines: list[str]) -> str:
    body = "\n".join(f"  - {line}" for line in lines)
    return f"invalid configuration ({len(lines)} problem{'s' if len(lines) > 1 else ''}):\n{body}"


# ----------------------------------------------------------------------- semantic checks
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
    design_chain) and wsl_eigen find them: the chain's angles and beta at the global F0 and
    boundary, then the scene's F0 and boundary (``scene.chain_for_scene``). A designed chain is
    built from its design (closed-form inverse of Eq. 2/6, milliseconds)."""
    sc = resolve_scene(config, sname)
    name = sc["chain"]
    key = (name, repr(sc["precompression_N"]), repr(sorted(sc["boundary"].items())), repr(sorted(sc["wsl"].items())))
    if key not in cache:
        mat = Material.from_config(config["material"])
        f0, bnd, ecc = float(config["precompression_N"]), Boundary.from_config(config["boundary"]), \
            config["contact_law"]["eccentricity"]
        if name in (config.get("chains") or {}):
            base = build_chain(name, config["chains"][name]["angles_deg"], mat, f0, bnd, ecc)
        else:
            spec = DesignSpec.from_config(name, resolve_design(config["designs"], name))
            base = design_chain(spec, mat, f0, bnd, ecc)
        chain = chain_from_table(name, base.angles_deg, base.beta, mat.mass, float(sc["precompression_N"]),
                                 Boundary.from_config(sc["boundary"]))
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
                           r"|^(?:\./)?results/wsl/(?:psd|eigen)_(?P<m>[^/]+)\.csv$")
_CHAIN_TARGET = re.compile(r"^(?:\./)?results/(?:chains/|tables/band_edges_|tables/eigenmodes_)(?P<n>[^/]+)\.csv$")


def unknown_target_problems(targets: list[str], config: Mapping[str, Any]) -> list[str]:
    """Requested output paths naming a scene or chain the config does not define (Snakemake
    itself would only say that no rule produces the path)."""
    problems: list[str] = []
    scenes = sorted(config.get("scenes") or {})
    chains = sorted(chain_names(config))
    for t in targets:
        m = _SCENE_TARGET.match(t)
        if m and (m["n"] or m["m"]) not in scenes:
            problems.append(f"target {t}: unknown scene {m['n'] or m['m']!r}. Known scenes: {scenes}. "
                            "Fix: request one of them or define the scene under 'scenes:'.")
        m = _CHAIN_TARGET.match(t)
        if m and m["n"] not in chains:
            problems.append(f"target {t}: unknown chain {m['n']!r}. Known chains: {chains}. "
                            "Fix: request one of them or define the chain under 'chains:'.")
    return problems


# ---------------------------------------------------------------------------- resolution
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


def resolve_scene(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Everything a scene's rules need, global settings merged with the scene's overrides."""
    scenes = config.get("scenes") or {}
    if name not in scenes:
        raise ConfigError(f"unknown scene {name!r}; known scenes: {sorted(scenes)}")
    sc = scenes[name]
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
        "material": copy.deepcopy(config["material"]),
        "precompression_N": sc.get("precompression_N", config["precompression_N"]),
        "boundary": _merge(config["boundary"], sc.get("boundary")),
        "solver": _merge(config["solver"], sc.get("solver")),
        "psd": _merge(config["psd"], sc.get("psd")),
        "wsl": _merge(config["wsl"], sc.get("wsl")),
        "paper_ref": sc.get("paper_ref"),
    }


def is_simplified(scene: Mapping[str, Any]) -> bool:
    """True when a resolved scene drops part of Eq. (4) (linear contacts or no damping)."""
    return scene["model"]["contact"] != "hertz" or scene["model"]["damping_tau_s"] is None


# ------------------------------------------------------------------------------ command line
def check_files(files: list[str | Path], base: str | Path = "config.yaml",
                schema: str | Path | None = None) -> MutableMapping[str, Any]:
    """What ``snakemake --configfile FILE ...`` would run with, checked before Snakemake sees it.

    Snakemake loads ``--configfile`` overlays before the Snakefile runs and reports a malformed
    one without line or column; this checks each file's YAML syntax (naming line and column),
    merges them onto ``base`` in order, as Snakemake does, and validates the result. Returns the
    validated configuration; raises ConfigError."""
    base = Path(base)
    schema = Path(schema) if schema is not None else base.resolve().parent / "workflow" / "schemas" / "config.schema.yaml"
    for f in [base, *files]:
        if not Path(f).is_file():
            raise ConfigError(f"{f}: no such file. Fix: give the path of a YAML config file.")
        check_yaml_file(f)
    merged, _ = merge_files(files, base)
    return validate_config(merged, schema)


def _leaves(node: Any, prefix: str = "") -> list[str]:
    """Dotted paths of the leaf values of a nested mapping."""
    if not isinstance(node, Mapping) or not node:
        return [prefix]
    return [p for k, v in node.items() for p in _leaves(v, f"{prefix}.{k}" if prefix else str(k))]


def merge_files(files: list[str | Path], base: str | Path = "config.yaml") -> tuple[dict[str, Any], list[str]]:
    """``base`` and the overlays ``files`` deep-merged in order, as Snakemake merges
    ``--configfile`` overlays, and one note per scene an overlay redefines (which file, which
    keys). Refuses (ConfigError) a merge that would mix two excitation kinds in one scene: the
    keys of both drives would survive the merge, a drive neither file contains."""
    merged: dict[str, Any] = {}
    notes: list[str] = []
    origin: dict[str, str] = {}  # scene -> file that defined it first
    for f in [Path(base), *map(Path, files)]:
        with open(f, encoding="utf-8") as fh:
            data = yaml.safe_load(fh) or {}
        if not isinstance(data, Mapping):
            raise ConfigError(f"{f}: the top level must be a mapping of 'key: value' entries, got "
                              f"{type(data).__name__}. Fix: write e.g. 'sweeps:' followed by indented keys.")
        new_scenes = data.get("scenes")
        old_scenes = merged.get("scenes")
        if isinstance(new_scenes, Mapping) and isinstance(old_scenes, Mapping):
            for name, sc in new_scenes.items():
                if name not in old_scenes or not isinstance(sc, Mapping):
                    continue
                old = old_scenes[name] if isinstance(old_scenes[name], Mapping) else {}
                k_old = (old.get("excitation") or {}).get("kind") if isinstance(old.get("excitation"), Mapping) else None
                k_new = (sc.get("excitation") or {}).get("kind") if isinstance(sc.get("excitation"), Mapping) else None
                if k_old and k_new and k_old != k_new:
                    raise ConfigError(
                        f"{f}: scenes.{name}.excitation.kind = {k_new!r} redefines scene {name!r} of "
                        f"{origin.get(name, base)}, whose excitation is a {k_old!r}; overlays are deep-merged, so "
                        f"the scene would mix the keys of both drives. Fix: give the {k_new} scene a new name "
                        f"in {f} (e.g. {name}_{k_new}), or change the scene in {origin.get(name, base)}.")
                keys = [f"scenes.{name}.{k}" for k in _leaves(sc)]
                notes.append(f"{f} redefines scene {name!r} of {origin.get(name, base)}: {', '.join(keys)}")
        if isinstance(new_scenes, Mapping):
            for name in new_scenes:
                origin.setdefault(name, str(f))
        merged = _merge(merged, data)
    return merged, notes


def main(argv: list[str] | None = None) -> int:
    """``python -m granular_wsl.pipeline.config [--base config.yaml] [OVERLAY.yaml ...]``: exit 0 and say so
    when the merged configuration is valid, else print every problem and exit 1."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m granular_wsl.pipeline.config",
                                 description="Check config.yaml and --configfile overlays before running Snakemake.")
    ap.add_argument("overlays", nargs="*", help="overlay files, in the order given to --configfile")
    ap.add_argument("--base", default="config.yaml", help="the workflow's config file (default: config.yaml)")
    args = ap.parse_args(argv)
    try:
        check_files(args.overlays, args.base)
        for note in merge_files(args.overlays, args.base)[1]:
            print(f"granular-wsl: {note}", file=sys.stderr)
    except ConfigError as err:
        print(f"granular-wsl: {err}", file=sys.stderr)
        return 1
    print(f"granular-wsl: {' + '.join([args.base, *args.overlays])}: valid configuration")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
