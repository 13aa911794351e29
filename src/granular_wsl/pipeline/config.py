"""Configuration: schema validation with human-readable errors, defaults, the semantic checks
of ``checks`` (then ``validity``), overlays, and the config command line: the one gate, which
Snakemake (``workflow/rules/common.smk``) and ``python -m granular_wsl.pipeline.config`` share.
Scenes are resolved by ``resolve``.

The schema lives in ``workflow/schemas/config.schema.yaml``; a property written as
``{$ref: other.schema.yaml}`` is replaced by that file (per-section schemas). Defaults in the
schema are filled into the config. Every error names the key, the value and what is allowed.
"""
from __future__ import annotations

import copy
import re
import sys
from pathlib import Path
from typing import Any, Callable, Mapping, MutableMapping, TypeVar

import jsonschema
import pandas as pd
import yaml

from ..studies.problem import Problem
from .checks import semantic_problems, unknown_target_problems
from .resolve import (
    ConfigError,
    _merge,
    is_simplified,
    resolve_scene,
    verification_scene_name,
)
from .scene import verification_problem

# ------------------------------------------------------------------------------ YAML syntax
# libyaml's safe loader when PyYAML was built with it (the same grammar as yaml.SafeLoader, ~10x faster)
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def check_yaml_file(path: str | Path) -> None:
    """Raise ConfigError naming the line and column where ``path`` stops being valid YAML
    (Snakemake's own message for a malformed config file gives neither). Missing file: no-op."""
    path = Path(path)
    if not path.is_file():
        return
    try:
        with open(path, encoding="utf-8") as f:
            yaml.load(f, Loader=_YAML_LOADER)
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
        schema = yaml.load(f, Loader=_YAML_LOADER)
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
        kind = ((err.schema.get("properties") or {}).get("kind") or {}).get("const")  # type: ignore[union-attr]
        of_kind = f" (the keys of kind {kind!r}; another kind's keys do not apply to it)" if kind else ""
        return (f"unknown key(s) {extra} in {where}. Allowed keys: {allowed}{of_kind}. "
                "Fix: correct the spelling or remove the key.")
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


# ------------------------------------------------------------------------------ command line
def check_files(files: list[str | Path], base: str | Path = "config.yaml",
                schema: str | Path | None = None) -> MutableMapping[str, Any]:
    """What ``snakemake --configfile FILE ...`` would run with, checked before Snakemake sees it.

    Snakemake loads ``--configfile`` overlays before the Snakefile runs and reports a malformed
    one without line or column; this checks each file's YAML syntax (naming line and column),
    merges them onto ``base`` in order, as Snakemake does, and passes the result through
    :func:`gate`. Returns the validated configuration; raises ConfigError."""
    for f in [base, *files]:
        if not Path(f).is_file():
            raise ConfigError(f"{f}: no such file. Fix: give the path of a YAML config file.")
        check_yaml_file(f)
    merged, _ = merge_files(_overlays(files, base), base)
    gate(merged, base=base, overlays=files, schema=schema)
    return merged


# ---------------------------------------------------------------------------------- the gate
def _overlays(files: Any, base: str | Path) -> list[Path]:
    """The overlay files, without ``base`` itself (``--configfile config.yaml`` overlays nothing),
    each inside the working directory named relative to it: Snakemake passes them as absolute
    paths, a user types them relative, and both messages name the same file the same way."""
    base, cwd = Path(base), Path.cwd()
    out = []
    for f in map(Path, files or []):
        if f.is_file() and base.is_file() and f.samefile(base):
            continue
        out.append(f.relative_to(cwd) if f.is_absolute() and f.is_relative_to(cwd) else f)
    return out


def gate(config: MutableMapping[str, Any], *, base: str | Path = "config.yaml", overlays: Any = (),
         schema: str | Path | None = None, targets: Any = ()) -> MutableMapping[str, Any]:
    """The one gate, shared by Snakemake (``workflow/rules/common.smk``) and the config command
    line (:func:`main`): raises ConfigError with the full message, else returns ``config``
    validated in place (defaults filled).

    ``config`` is ``base`` with the ``overlays`` deep-merged in order (what Snakemake runs with
    after ``--configfile OVERLAY ...``). In turn: the overlays' merge onto ``base`` is checked
    (an overlay that changes a scene's excitation kind is refused; each scene an overlay
    redefines is noted on stderr), then :func:`validate_config` against ``schema`` (default:
    ``workflow/schemas/config.schema.yaml`` beside ``base``), then the requested ``targets``
    (output paths naming an unknown scene or chain; other arguments are ignored)."""
    base = Path(base)
    files = _overlays(overlays, base)
    if files and base.is_file():
        for note in merge_files(files, base)[1]:
            print(f"granular-wsl: {note}", file=sys.stderr)
    schema = Path(schema) if schema is not None else base.resolve().parent / "workflow" / "schemas" / "config.schema.yaml"
    validate_config(config, schema)
    problems = unknown_target_problems([str(t) for t in targets], config)
    if problems:
        raise ConfigError("\n".join(problems))
    return config


def check_report_inputs(argv: list[str], targets: list[str]) -> None:
    """``snakemake --report`` (in ``argv``) on a partial run: raise ConfigError listing every
    missing file of ``targets`` (the default target's outputs) and the command that builds them
    (Snakemake itself stops at the first). No-op without ``--report`` or with explicit
    ``results/`` targets (Snakemake checks their inputs)."""
    if not any(a == "--report" or a.startswith("--report=") for a in argv):
        return
    if any(a.startswith(("results/", "./results/")) for a in argv):
        return
    missing = [t for t in sorted(set(targets)) if not Path(t).exists()]
    if missing:
        raise ConfigError(
            f"the report needs the outputs of a complete run; {len(missing)} file"
            f"{'s are' if len(missing) > 1 else ' is'} missing:\n"
            + "\n".join(f"  - {m}" for m in missing)
            + "\nFix: build them with `snakemake --cores 2` (with the same --configfile/--config "
            "options), then run `snakemake --report report.html` again."
        )


T = TypeVar("T")


def exit_on_config_error(check: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``check(*args, **kwargs)`` as the workflow's files run the gate: on ConfigError, print
    ``granular-wsl: <message>`` to stderr and raise SystemExit(1), which stops Snakemake while it
    reads the workflow, before it plans or runs any job. (Snakemake shows an exception raised
    there with the file and line of the call and the stack of package lines below it.)"""
    try:
        return check(*args, **kwargs)
    except ConfigError as err:
        print(f"granular-wsl: {err}", file=sys.stderr)
        raise SystemExit(1) from None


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
            data = yaml.load(fh, Loader=_YAML_LOADER) or {}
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


def problem_from_config(config_file: str | Path, scene_name: str = "chirp") -> Problem:
    """The verification problem of ``scene_name`` straight from a config file (validated against
    ``workflow/schemas/`` beside it, defaults filled): for benchmarks and tests, which then run on
    exactly the chain, material and drive the pipeline would use. The scene's chain must be one of
    the config's ``chains`` (a designed chain needs the pipeline's design step)."""
    config_file = Path(config_file)
    cfg = check_files([], base=config_file)
    sc = resolve_scene(cfg, scene_name)
    chains = cfg.get("chains") or {}
    if sc["chain"] not in chains:
        raise ConfigError(f"{config_file}: scene {scene_name!r} runs on {sc['chain']!r}, which is not under 'chains:' "
                          "(a designed chain). Fix: name a scene on a configured chain.")
    table = pd.DataFrame({"angle_deg": [float(a) for a in chains[sc["chain"]]["angles_deg"]]})
    return verification_problem(sc, table, cfg["contact_law"]["eccentricity"])


def main(argv: list[str] | None = None) -> int:
    """``python -m granular_wsl.pipeline.config [--base config.yaml] [OVERLAY.yaml ...]``: exit 0 and say so
    when the merged configuration passes the gate (what ``snakemake --configfile OVERLAY.yaml ...``
    runs with), else print every problem and exit 1."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m granular_wsl.pipeline.config",
                                 description="Check config.yaml and --configfile overlays before running Snakemake.")
    ap.add_argument("overlays", nargs="*", help="overlay files, in the order given to --configfile")
    ap.add_argument("--base", default="config.yaml", help="the workflow's config file (default: config.yaml)")
    args = ap.parse_args(argv)
    overlays = [str(o) for o in _overlays(args.overlays, args.base)]
    try:
        check_files(overlays, args.base)
    except ConfigError as err:
        print(f"granular-wsl: {err}", file=sys.stderr)
        return 1
    print(f"granular-wsl: {' + '.join([args.base, *overlays])}: valid configuration")
    return 0


__all__ = ["ConfigError", "check_files", "check_report_inputs", "check_yaml_file", "exit_on_config_error", "gate",
           "is_simplified", "load_schema", "merge_files", "problem_from_config", "resolve_scene", "semantic_problems", "unknown_target_problems", "validate_config",
           "verification_scene_name"]


if __name__ == "__main__":
    raise SystemExit(main())
