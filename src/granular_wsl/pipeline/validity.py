"""What the physics of each chain and scene allows, checked before any job runs (after the
section checks of ``pipeline.checks`` pass): Hertz validity of every contact (static overlap
against the radius, contact ellipse against the cylinder height, Eq. 1-2), the drive (reachable
at the wall, weakly nonlinear unless the scene asks otherwise), sampling (the drive and the
chain's optical band below Nyquist and inside the PSD range), the memory of the output against
the machine, the integrator's routing (an explicit method on a stiff problem), and the WSL labels
of GMSP scenes. Each scene and chain is checked through the same functions its jobs use
(``pipeline.scene``, ``integrate.stiffness``), so the gate and the jobs agree.

Results that need a linear-response computation (the gain of a force target, the eigenmodes)
are kept in an on-disk cache keyed by the hash of the scene's resolved settings and the code
fingerprint: a Snakemake call whose config did not change reads them back in milliseconds. The
cache lives in ``$GRANULAR_WSL_CACHE/checks`` (default ``~/.cache/granular-wsl/checks``); it only
memoises, removing it changes no result, and a folder that cannot be written is not used. The
memory check compares with ``$GRANULAR_WSL_MEMORY_BYTES`` when set, else this machine's memory."""
from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping

from ..analysis.wsl import WSLCriteria, pick_wsl_from_modes
from ..integrate.base import SimulationError, Solver
from ..integrate.methods import EXPLICIT_METHODS
from ..integrate.stiffness import choose_method
from ..physics.chain import Chain, build_chain, local_band_edges
from ..physics.contact import hertz_validity_problems, min_valid_angle_deg
from ..physics.excitation import drive_max_frequency_hz
from ..physics.linear import eigenmodes, max_frequency_hz
from ..physics.params import Boundary, Material
from ..studies.design import DesignSpec, design_chain
from .design_config import fit_source, resolve_design
from .provenance import config_hash
from .resolve import chain_settings, resolve_scene
from .scene import drive_amplitude, excitation_shape, model_for_scene

#: one scene's output may hold at most this fraction of the machine's memory: the simulate job
#: holds u and v while writing them, and the PSD, space-time and LDV jobs read v back, two at a time
MEMORY_FRACTION = 0.25


# -------------------------------------------------------------------------------------- cache
def _cache_dir() -> Path:
    env = os.environ.get("GRANULAR_WSL_CACHE")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "granular-wsl"
    return base / "checks"


#: the package's sources whose code the cached results depend on (an edit elsewhere keeps the cache)
CODE_USED = ("physics", "integrate/stiffness.py", "integrate/base.py", "integrate/methods.py", "integrate/tableau.py",
             "analysis/wsl.py", "studies/design.py", "studies/design_fit.py", "studies/problem.py",
             "pipeline/validity.py", "pipeline/scene.py", "pipeline/resolve.py")


@functools.lru_cache(maxsize=1)
def code_key() -> str:
    """sha256 (16 hex digits) of :data:`CODE_USED` (relative path and content of each file)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for item in CODE_USED:  # a moved or removed file changes the hash (its path is gone), never fails
        files = sorted((root / item).rglob("*.py")) if (root / item).is_dir() else [root / item]
        for f in (f for f in files if f.is_file()):
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _cached(kind: str, payload: Any, compute: Any) -> Any:
    """``compute()`` (JSON-serialisable), memoised on disk by the hash of ``payload``, the code it
    runs (:func:`code_key`) and ``kind``."""
    key = config_hash([kind, payload, code_key()])
    path = _cache_dir() / f"{kind}-{key}.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        pass
    value = compute()
    try:  # atomic: a reader never sees half a file
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False, suffix=".part") as f:
            json.dump(value, f)
        os.replace(f.name, path)
    except OSError:
        pass
    return value


# ------------------------------------------------------------------------------ chains, scenes
def _chain_angles(config: Mapping[str, Any], name: str, material: Material, f0: float,
                  boundary: Boundary) -> list[float] | None:
    """The contact angles of chain ``name``: given, or a hand-given design's (closed form); None
    for a fitted design (known only after rule design_fit)."""
    if name in (config.get("chains") or {}):
        return [float(a) for a in config["chains"][name]["angles_deg"]]
    designs = config.get("designs") or {}
    if name not in designs or fit_source(designs, name):
        return None
    settings, ecc = resolve_design(designs, name), chain_settings(config, name)["eccentricity"]
    spec = DesignSpec.from_config(name, settings)
    return _cached("design_angles", [name, settings, sorted(vars(material).items()), f0, vars(boundary), ecc],
                   lambda: [float(a) for a in design_chain(spec, material, f0, boundary, ecc).angles_deg])


def _physical(config: Mapping[str, Any], sc: Mapping[str, Any]) -> tuple[Material, float, Boundary]:
    return (Material.from_config(sc["material"]), float(sc["precompression_N"]),
            Boundary.from_config(sc["boundary"]))


def chain_validity_problems(config: Mapping[str, Any]) -> list[str]:
    """Hertz validity of every configured chain at its own material and F0 (``resolve.chain_settings``:
    its tables are built there), and of the angle-tolerance Monte Carlo's perturbed angles."""
    out: list[str] = []
    for name, ch in sorted((config.get("chains") or {}).items()):
        own = chain_settings(config, name)
        mat, f0, ecc = Material.from_config(own["material"]), float(own["precompression_N"]), own["eccentricity"]
        angles = [float(a) for a in ch["angles_deg"]]
        out += _cached("hertz", [angles, dict(own["material"]), f0, ecc, f"chains.{name}"],
                       lambda: hertz_validity_problems(angles, mat, f0, ecc, where=f"chains.{name}"))
    sweeps = config.get("sweeps") or {}
    if sweeps.get("chain") in (config.get("chains") or {}):
        grid = "full" if sweeps.get("full_size") else "default"
        hw = max(sweeps["angle_tolerance"][grid]["half_widths_deg"])
        amin = min(float(a) for a in config["chains"][sweeps["chain"]]["angles_deg"])
        own = chain_settings(config, sweeps["chain"])
        mat, f0, ecc = Material.from_config(own["material"]), float(own["precompression_N"]), own["eccentricity"]
        bound = _cached("min_angle", [dict(own["material"]), f0, ecc],
                        lambda: min_valid_angle_deg(mat, f0, ecc))
        if hw < amin and amin - hw < bound:
            out.append(f"sweeps.angle_tolerance.{grid}.half_widths_deg: got {hw!r}; chain {sweeps['chain']!r}'s "
                       f"smallest angle {amin:g} deg minus it ({amin - hw:g} deg) is below {bound:.3g} deg, where the "
                       f"Hertz contact ellipse becomes longer than the cylinder (F0 = {f0:g} N). Fix: keep it <= "
                       f"{amin - bound:.3g} deg.")
    return out


def scene_validity_problems(config: Mapping[str, Any], sname: str) -> list[str]:
    """Everything the physics of scene ``sname`` allows, before any of its jobs runs (cached
    by its resolved settings; the memory estimate, which depends on the machine, is not)."""
    sc = resolve_scene(config, sname)
    out = _memory_problems(config, sc)
    if out:  # its linear response would be as long as its record: fix the record first
        return out
    own = chain_settings(config, sc["chain"])  # a design is built at its chain's settings, then runs at the scene's
    angles = _chain_angles(config, sc["chain"], Material.from_config(own["material"]), float(own["precompression_N"]),
                           Boundary.from_config(own["boundary"]))
    if angles is None:  # a fitted design: its chain exists only after rule design_fit
        return out + _sampling_problems(config, sc, None, None)
    payload = {"scene": sc, "angles": angles}
    return out + _cached("scene", payload, lambda: _scene_physics(config, sc, angles))


def _scene_physics(config: Mapping[str, Any], sc: Mapping[str, Any], angles: list[float]) -> list[str]:
    key = f"scenes.{sc['scene']}"
    mat, f0, bnd = _physical(config, sc)
    ecc = sc["eccentricity"]
    out = hertz_validity_problems(angles, mat, f0, ecc, where=f"{key} (chain {sc['chain']!r}, its F0 and material)")
    if out:
        return out
    chain = build_chain(sc["chain"], angles, mat, f0, bnd, ecc)
    exc = sc["excitation"]
    wsl_freqs = None
    if exc["kind"] == "gmsp" and isinstance(exc.get("f_center_hz"), str):
        labels = _wsl_labels(chain, sc)
        if exc["f_center_hz"] not in labels:
            return [f"{key}.excitation.f_center_hz: got {exc['f_center_hz']!r}, but the eigenmodes of chain "
                    f"{sc['chain']!r} (this scene's F0 and boundary) hold {list(labels) or 'no WSL'}. Fix: "
                    + (f"use one of {list(labels)} or a frequency in Hz." if labels else
                       "give the centre frequency in Hz.")]
        wsl_freqs = labels
    shape = excitation_shape(sc, wsl_freqs)
    out += _sampling_problems(config, sc, chain, shape)
    model = model_for_scene(sc)
    try:
        drive_amplitude(sc, chain, model, shape)
    except ValueError as err:
        out.append(str(err))
    out += _routing_problems(config, sc, chain, shape, model)
    return out


def _wsl_labels(chain: Chain, sc: Mapping[str, Any]) -> dict[str, float]:
    """WSL label -> frequency among the eigenmodes of the scene's chain, as rule wsl_eigen finds them."""
    peaks = pick_wsl_from_modes(eigenmodes(chain), local_band_edges(chain), WSLCriteria(**sc["wsl"]))
    return {p.label: float(p.freq_hz) for p in peaks}


def _sampling_problems(config: Mapping[str, Any], sc: Mapping[str, Any], chain: Chain | None,
                       shape: Any) -> list[str]:
    """The drive below Nyquist of the output sampling; for PSD products, the chirp's band and (for
    WSL tables) the chain's optical band inside the PSD range and below the LDV's anti-alias cut."""
    key = f"scenes.{sc['scene']}"
    exc = sc["excitation"]
    if shape is None:  # a fitted design: the drive's numbers are known without its chain
        if isinstance(exc.get("f_center_hz"), str):
            return []
        try:
            shape = excitation_shape(sc)
        except ValueError as err:
            return [str(err)]
    f_drive = drive_max_frequency_hz(shape)
    if shape.broadband and chain is not None:  # every mode is excited: the record must resolve the top one
        f_drive = max(f_drive, max_frequency_hz(chain))
    dt = float(sc["solver"]["dt_sample_s"])
    nyquist = 0.5 / dt
    raw = config["scenes"][sc["scene"]]
    where_dt = f"{key}.solver.dt_sample_s" if "dt_sample_s" in (raw.get("solver") or {}) else "solver.dt_sample_s"
    if not f_drive < nyquist:
        return [f"{where_dt} = {dt:g} s (scene {sc['scene']!r}): its Nyquist frequency {nyquist:g} Hz is not above "
                f"the drive's highest frequency {f_drive:g} Hz, so the sampled record aliases the drive and no WSL "
                f"peak can be found. Fix: dt_sample_s <= {0.125 / f_drive:.3g} s (4 samples per period of {f_drive:g} "
                "Hz; the paper samples every 1e-06 s)."]
    products = set(sc["products"])
    psd_products = products & {"psd", "wsl_peaks", "experiment"} or (products & {"fig5"} and exc["kind"] == "chirp")
    if not psd_products:
        return []
    tops = {"the chirp's band": f_drive} if exc["kind"] == "chirp" else {}
    if chain is not None and products & {"wsl_peaks", "experiment"}:
        tops[f"the optical band of chain {sc['chain']!r} (where its WSLs lie)"] = float(local_band_edges(chain)["f_c_hz"].max())
    if not tops:
        return []
    what, top = max(tops.items(), key=lambda kv: kv[1])
    out: list[str] = []
    psd_top = min(float(sc["psd"]["f_max_hz"]), nyquist)
    if top > psd_top:
        where = f"{key}.psd.f_max_hz" if "f_max_hz" in (raw.get("psd") or {}) else "psd.f_max_hz"
        out.append(f"{where} = {sc['psd']['f_max_hz']:g} Hz (scene {sc['scene']!r}): the PSD stops at {psd_top:g} Hz "
                   f"but {what} reaches {top:g} Hz; WSL peaks above it would be missing without a word. Fix: "
                   f"f_max_hz >= {top:.6g}" + (f" and dt_sample_s <= {0.5 / top:.3g} s." if top >= nyquist else "."))
    ldv = config.get("experiment") or {}
    rate = float(ldv.get("sampling_rate_hz", 1.0 / dt))
    if "experiment" in products and rate < 1.0 / dt and ldv.get("anti_alias", True) and top > 0.45 * rate:
        out.append(f"experiment.sampling_rate_hz = {rate:g} Hz: its anti-alias filter cuts at 0.45 f_s = {0.45 * rate:g} "
                   f"Hz, below {what} of scene {sc['scene']!r} ({top:g} Hz); the experiment's WSLs would be filtered "
                   f"out. Fix: sampling_rate_hz >= {top / 0.45:.3g} Hz.")
    return out


def _memory_problems(config: Mapping[str, Any], sc: Mapping[str, Any]) -> list[str]:
    """The output's u and v (8 bytes each) against MEMORY_FRACTION of the machine's memory."""
    n = n_particles(config, sc["chain"])
    if n is None:
        return []
    dt, dur = float(sc["solver"]["dt_sample_s"]), float(sc["duration_s"])
    n_t = math.floor(dur / dt) + 1
    need = 8.0 * n_t * (2 * n + 3)  # u, v (n_t x N each), t, u0, f_wall
    have = machine_memory_bytes()
    if have is None or need <= MEMORY_FRACTION * have:
        return []
    return [f"scenes.{sc['scene']}.duration_s = {dur:g} s: its output holds {n_t:.3g} samples of u and v for "
            f"{n} particles ({need / 1e9:.3g} GB at dt_sample_s = {dt:g} s), more than {MEMORY_FRACTION:g} of this "
            f"machine's {have / 1e9:.3g} GB. Fix: check the unit (duration_s is in seconds: 0.04 for 40 ms), or a "
            f"coarser solver.dt_sample_s (<= {dur * 8.0 * (2 * n + 3) / (MEMORY_FRACTION * have):.3g} s fits)."]


def machine_memory_bytes() -> float | None:
    """The memory a job may use, bytes: ``$GRANULAR_WSL_MEMORY_BYTES`` when set (e.g. on a cluster's
    submit host, the compute nodes' memory), else this machine's physical memory (None where the OS
    does not say)."""
    env = os.environ.get("GRANULAR_WSL_MEMORY_BYTES")
    if env:
        return float(env)
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def n_particles(config: Mapping[str, Any], name: str) -> int | None:
    """Particles of the config's chain or design ``name`` (None: no such chain)."""
    if name in (config.get("chains") or {}):
        return len(config["chains"][name]["angles_deg"]) + 1
    designs = config.get("designs") or {}
    if name in designs:
        return int(resolve_design(designs, name).get("n_contacts", 20)) + 1
    return None


def chain_lengths(config: Mapping[str, Any]) -> list[int]:
    """The particle counts of every chain and design of the config, sorted: the lengths for which
    the pipeline's jobs run DOP853 kernels specialised for their length
    (``integrate.dop853.specialise_kernels``, set by ``workflow/rules/common.smk``)."""
    names = [*(config.get("chains") or {}), *(config.get("designs") or {})]
    return sorted({n for n in (n_particles(config, name) for name in names) if n is not None})


def _routing_problems(config: Mapping[str, Any], sc: Mapping[str, Any], chain: Chain, shape: Any,
                      model: Any) -> list[str]:
    """An explicit method on a stiff problem, refused as ``integrate.simulate`` would refuse it."""
    method = sc["solver"]["method"]
    if method not in EXPLICIT_METHODS:
        return []
    where = (f"scenes.{sc['scene']}.solver.method" if "method" in (config["scenes"][sc["scene"]].get("solver") or {})
             else f"solver.method (scene {sc['scene']!r})")
    solver = Solver(method, float(sc["solver"]["rtol"]), float(sc["solver"]["atol"]), float(sc["solver"]["dt_sample_s"]))
    try:
        choose_method(chain, model, shape, solver, float(sc["duration_s"]), strict=True)
    except SimulationError as err:
        return [f"{where}: {err}."]
    return []


def validity_problems(config: Mapping[str, Any]) -> list[str]:
    """Every chain (:func:`chain_validity_problems`) and scene (:func:`scene_validity_problems`),
    each problem once."""
    out = chain_validity_problems(config)
    if out:  # the scenes are built on these chains: fix them first
        return out
    for sname in sorted(config.get("scenes") or {}):
        designs = config.get("designs") or {}
        sc = config["scenes"][sname]
        fc = (sc.get("excitation") or {}).get("f_center_hz")
        if isinstance(fc, str) and sc.get("chain") in designs and fit_source(designs, sc["chain"]):
            out.append(f"scenes.{sname}.excitation.f_center_hz: got {fc!r}, but chain {sc['chain']!r} is a fitted "
                       f"design (designs.{fit_source(designs, sc['chain'])}): its angles are known only after rule "
                       "design_fit, so no WSL label can be checked before the run. Fix: give the centre frequency in Hz.")
            continue
        try:
            out += scene_validity_problems(config, sname)
        except (ValueError, ArithmeticError) as err:
            out.append(f"scenes.{sname}: its chain {sc.get('chain')!r} cannot be built ({err}). Fix: check the "
                       "chain's angles and the material.")
    return list(dict.fromkeys(out))
