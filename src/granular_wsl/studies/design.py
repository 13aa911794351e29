"""Inverse design of contact angles for a target optical band-edge profile (paper Sec. III D, Fig. 5).

The paper tilts the lower optical band edge f_b linearly or quadratically along the chain by
choosing the contact angles, "back calculated from the desired stiffness distribution" through
the contact law, Eq. (2), with angle steps as small as 0.3 deg; it does not list the angles
(docs/paper_notes.md 10). Here the chain is a dimer whose soft contacts keep one angle (90 deg by
default, the softest contact) and whose hard contacts are graded:

1. target f_b per unit cell (Eq. 6: omega_b = sqrt(2 k_h / m)) -> k_h = m (2 pi f_b)^2 / 2;
2. k_h -> beta_h = (k_h / (3/2 F0^(1/3)))^(3/2) (docs/paper_notes.md 1: k = 3/2 beta^(2/3) F0^(1/3));
3. beta_h -> alpha by a bracketing root finder (``scipy.optimize.brentq``) on beta(alpha) of
   Eq. (2).

Step 3 is well posed because beta(alpha) decreases strictly and monotonically from +inf
(alpha -> 0, line contact) to the Hertz sphere value at alpha = 90 deg, for both eccentricity
models (checked on a dense grid in ``tests/unit/studies/test_design.py``): every k >= k(90 deg) has exactly
one angle in (0, 90], and no k below k(90 deg) is reachable. So f_b can never fall below
f_a = sqrt(2 k(90 deg) / m) / (2 pi) ~ 9.93 kHz for the paper's cylinders (the soft contacts
also sit at 90 deg, so k_h >= k_s holds automatically).

Rounding to an angle resolution (0.3 deg: the paper's finest step; 2.5 deg: its experiment's)
happens after the inversion, on the angles, as a machinist would.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Literal, Mapping, Sequence

import numpy as np
import pandas as pd
import scipy
from numpy.typing import ArrayLike, NDArray

from ..analysis import bloch
from ..integrate.base import Simulation
from ..physics.chain import Chain, build_chain, local_band_edges
from ..physics.contact import (
    MIN_ANGLE_DEG,
    Eccentricity,
    check_angle,
    hertz_beta,
    linear_stiffness,
)
from ..physics.excitation import GaussianPulse
from ..physics.params import Boundary, Material
from .design_fit import search_axes
from .linear_response import ChainSetup, pulse_metrics

Profile = Literal["linear", "quadratic"]
Graded = Literal["even", "odd"]
PROFILES: tuple[str, ...] = ("linear", "quadratic")
GRADED: tuple[str, ...] = ("even", "odd")
#: lower end of the root bracket: the smallest angle at which Eq. (2) is evaluated
ALPHA_MIN_DEG = MIN_ANGLE_DEG


def stiffness_of_angle(alpha_deg: float, material: Material, precompression_N: float,
                       model: Eccentricity = "approx") -> float:
    """k(alpha) = 3/2 beta(alpha)^(2/3) F0^(1/3), N/m (Eq. 2 and the text after Eq. 5)."""
    return float(linear_stiffness(hertz_beta(alpha_deg, material, model), precompression_N))


def beta_for_stiffness(k_N_per_m: float, precompression_N: float) -> float:
    """beta = (k / (3/2 F0^(1/3)))^(3/2), the inverse of ``contact.linear_stiffness``."""
    return float((k_N_per_m / (1.5 * precompression_N ** (1.0 / 3.0))) ** 1.5)


def angle_for_stiffness(k_N_per_m: float, material: Material, precompression_N: float,
                        model: Eccentricity = "approx", *, key: str = "target stiffness") -> float:
    """The unique contact angle alpha in (0, 90] deg with k(alpha) = k_N_per_m (inverse Eq. 2).

    beta(alpha) is strictly decreasing on (0, 90] (module docstring), so ``brentq`` on
    [ALPHA_MIN_DEG, 90] finds the single root to ~1e-12 deg.
    """
    k = float(k_N_per_m)
    k90 = stiffness_of_angle(90.0, material, precompression_N, model)
    if not math.isfinite(k) or k < k90 * (1 - 1e-12):
        raise ValueError(
            f"{key}: got k = {k!r} N/m, below k(90 deg) = {k90:.6g} N/m, the softest contact of "
            "two crossed cylinders: no angle reaches it. Fix: raise the target (for a band edge, "
            f"f_b >= {math.sqrt(2 * k90 / material.mass) / (2 * math.pi):.6g} Hz).")
    if k <= k90:
        return 90.0
    kmax = stiffness_of_angle(ALPHA_MIN_DEG, material, precompression_N, model)
    if k >= kmax:
        raise ValueError(f"{key}: got k = {k!r} N/m, above k({ALPHA_MIN_DEG} deg) = {kmax:.6g} N/m "
                         "(a near line contact). Fix: lower the target.")
    log_beta = math.log(beta_for_stiffness(k, precompression_N))

    def residual(a: float) -> float:
        return math.log(hertz_beta(a, material, model)) - log_beta

    return float(scipy.optimize.brentq(residual, ALPHA_MIN_DEG, 90.0, xtol=1e-13, rtol=1e-14, maxiter=200))


@functools.lru_cache(maxsize=1 << 16)
def _cached_angle_for_stiffness(k_N_per_m: float, material: Material, precompression_N: float,
                                model: Eccentricity) -> float:
    """``angle_for_stiffness`` remembered per (k, material, F0, model): the cells of the designs of
    a grid search share their target stiffnesses (every graded/soft variant of one f_b profile has
    the same ones), and each root costs ~15 evaluations of Eq. (2)."""
    return angle_for_stiffness(k_N_per_m, material, precompression_N, model)


def stiffness_for_band_edge(f_b_hz: ArrayLike, mass: float) -> NDArray[np.float64]:
    """Hard stiffness k_h = m (2 pi f_b)^2 / 2 giving lower optical edge f_b (inverse Eq. 6)."""
    f = np.asarray(f_b_hz, dtype=float)
    return mass * (2 * np.pi * f) ** 2 / 2.0


def band_edge_profile(profile: Profile, n_cells: int, f_b_start_hz: float, f_b_end_hz: float,
                      f_b_mid_hz: float | None = None) -> NDArray[np.float64]:
    """Target lower optical band edge f_b (Hz) of unit cells 1..n_cells.

    ``linear``: straight line from f_b_start_hz (cell 1, actuator side) to f_b_end_hz (last cell).
    ``quadratic``: the parabola through (0, start), (1/2, mid), (1, end) in x = (cell-1)/(n-1).
    """
    if n_cells < 2:
        raise ValueError(f"band_edge_profile needs at least 2 unit cells, got n_cells={n_cells}")
    x = np.linspace(0.0, 1.0, n_cells)
    if profile == "linear":
        if f_b_mid_hz is not None:
            raise ValueError("designs.<name>.f_b_mid_hz is only for profile 'quadratic'; "
                             f"got {f_b_mid_hz!r} with profile 'linear'. Fix: remove it.")
        return f_b_start_hz + (f_b_end_hz - f_b_start_hz) * x
    if profile == "quadratic":
        if f_b_mid_hz is None:
            raise ValueError("designs.<name>.f_b_mid_hz is required for profile 'quadratic' "
                             "(the band edge at the middle cell). Fix: add it.")
        # Lagrange basis on the nodes 0, 1/2, 1
        return (f_b_start_hz * 2 * (x - 0.5) * (x - 1) - f_b_mid_hz * 4 * x * (x - 1)
                + f_b_end_hz * 2 * x * (x - 0.5))
    raise ValueError(f"designs.<name>.profile must be one of {PROFILES}, got {profile!r}")


def round_angles(angles_deg: ArrayLike, resolution_deg: float | None) -> NDArray[np.float64]:
    """Angles rounded to the nearest multiple of ``resolution_deg`` (None or 0: unchanged).

    A result of 0 (a line contact, outside the model) is raised to one step.
    """
    a = np.asarray(angles_deg, dtype=float)
    if resolution_deg is None or resolution_deg == 0:
        return a.copy()
    if not (math.isfinite(resolution_deg) and 0 < resolution_deg <= 90):
        raise ValueError(f"angle_resolution_deg must lie in (0, 90], got {resolution_deg!r}")
    r = np.round(a / resolution_deg) * resolution_deg
    r = np.clip(r, resolution_deg, 90.0)
    return np.round(r, 10)  # strip float noise such as 40.199999999


@dataclass(frozen=True)
class DesignSpec:
    """One Fig. 5 design: which contacts are graded and the target f_b profile along the chain."""

    name: str
    profile: Profile
    f_b_start_hz: float
    f_b_end_hz: float
    f_b_mid_hz: float | None = None
    graded_contacts: Graded = "even"
    soft_angle_deg: float = 90.0
    n_contacts: int = 20
    angle_resolution_deg: float | None = None
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        key = f"designs.{self.name}"
        if self.profile not in PROFILES:
            raise ValueError(f"{key}.profile must be one of {PROFILES}, got {self.profile!r}")
        if self.graded_contacts not in GRADED:
            raise ValueError(f"{key}.graded_contacts must be one of {GRADED}, got {self.graded_contacts!r}")
        if self.n_contacts < 2 or self.n_contacts % 2:
            raise ValueError(f"{key}.n_contacts must be an even number >= 2 (whole dimer cells), "
                             f"got {self.n_contacts!r}")
        check_angle(self.soft_angle_deg, key=f"{key}.soft_angle_deg")

    @classmethod
    def from_config(cls, name: str, cfg: Mapping[str, Any]) -> "DesignSpec":
        known = {"profile", "f_b_start_hz", "f_b_end_hz", "f_b_mid_hz", "graded_contacts",
                 "soft_angle_deg", "n_contacts", "angle_resolution_deg"}
        kw = {k: cfg[k] for k in known if k in cfg}
        extra = {k: v for k, v in cfg.items() if k not in known}
        return cls(name=name, extra=extra, **kw)

    @property
    def graded_index(self) -> NDArray[np.int64]:
        """0-based indices of the graded (hard) contacts."""
        start = 1 if self.graded_contacts == "even" else 0
        return np.arange(start, self.n_contacts, 2)

    def target_f_b_hz(self) -> NDArray[np.float64]:
        return band_edge_profile(self.profile, self.n_contacts // 2, self.f_b_start_hz,
                                 self.f_b_end_hz, self.f_b_mid_hz)


def design_angles(spec: DesignSpec, material: Material, precompression_N: float,
                  model: Eccentricity = "approx", *, rounded: bool = True) -> NDArray[np.float64]:
    """Contact angles (deg, N-1 of them) realising ``spec``; rounded to its resolution if asked.

    Soft contacts get ``soft_angle_deg``; graded contact i of cell c gets the angle whose
    stiffness gives the target f_b of cell c (Eq. 6 inverted, then Eq. 2 inverted).
    """
    f_b = spec.target_f_b_hz()
    k_h = stiffness_for_band_edge(f_b, material.mass)
    angles = np.full(spec.n_contacts, float(spec.soft_angle_deg))
    k_s = stiffness_of_angle(spec.soft_angle_deg, material, precompression_N, model)
    for c, (j, k) in enumerate(zip(spec.graded_index, k_h), start=1):
        if k < k_s:
            raise ValueError(
                f"designs.{spec.name}: target f_b = {f_b[c - 1]:.6g} Hz in cell {c} needs "
                f"k_h = {k:.6g} N/m, softer than the soft contacts ({k_s:.6g} N/m at "
                f"{spec.soft_angle_deg} deg); Eq. (6) needs k_s <= k_h. Fix: raise f_b there.")
        try:
            angles[j] = _cached_angle_for_stiffness(float(k), material, float(precompression_N), model)
        except ValueError:  # the same call again, for the message naming the design, cell and contact
            angle_for_stiffness(k, material, precompression_N, model,
                                key=f"designs.{spec.name} cell {c} (contact {j + 1})")
            raise
    return round_angles(angles, spec.angle_resolution_deg) if rounded else angles


def design_chain(spec: DesignSpec, material: Material, precompression_N: float, boundary: Boundary,
                 model: Eccentricity = "approx") -> Chain:
    """The designed chain (angles rounded to ``spec.angle_resolution_deg``), via ``build_chain``."""
    angles = design_angles(spec, material, precompression_N, model)
    return build_chain(spec.name, angles, material, precompression_N, boundary, model)


def achieved_band_edges(chain: Chain) -> dict[str, NDArray[np.float64]]:
    """Eq. (6) band edges of the chain's disjoint unit cells (contacts 2c-1, 2c), in Hz."""
    edges = local_band_edges(chain)
    cell = edges["is_unit_cell"] == 1.0
    return {k: v[cell] for k, v in edges.items()}


def in_band_cells(chain: Chain, f_hz: float) -> NDArray[np.int64]:
    """Unit cells c (1-based; centre particle 2c) whose local optical band [f_b, f_c] of Eq. (6)
    contains f_hz: where a WSL at f_hz can live in the local-band picture (Fig. 2b)."""
    e = achieved_band_edges(chain)
    return np.flatnonzero((e["f_b_hz"] <= f_hz) & (f_hz <= e["f_c_hz"])) + 1


def evaluate_design(spec: DesignSpec, setup: ChainSetup, f_min_hz: float = 100.0,
                    f_max_hz: float = 3000.0) -> dict[str, float]:
    """Localisation range and BO period of a design under the pulse of ``setup`` (material, F0,
    boundary, GMSP, damping tau, record length, energy fraction, eccentricity, sampling step), from
    the linearised chain, the BO frequency searched in [``f_min_hz``, ``f_max_hz``] (Hz):
    :func:`evaluate_designs` of one design (raises its ValueError)."""
    out = evaluate_designs([spec], setup, f_min_hz, f_max_hz)[0]
    if isinstance(out, ValueError):
        raise out
    return out


#: designs evaluated together: at most 32, and their response arrays (about ten of chains x
#: particles x samples doubles) within this many bytes
CHUNK, CHUNK_BYTES = 32, 256 * 2**20


def evaluate_designs(specs: Sequence[DesignSpec], setup: ChainSetup, f_min_hz: float = 100.0,
                     f_max_hz: float = 3000.0) -> list[dict[str, float] | ValueError]:
    """Localisation range and BO period of each design under the pulse of ``setup``, from the
    linearised chain (Eq. 5): its angles (``design_angles``, rounded to its resolution), then
    ``linear_response.pulse_metrics`` of the designs of one length together (``CHUNK`` at a time,
    fewer for long records).
    A design the contact law cannot realise, or whose evaluation fails, gets its ValueError in
    its place. The pipeline's figures and BO table use the full Hertz simulation instead.
    """
    out: list[dict[str, float] | ValueError] = [ValueError("not evaluated")] * len(specs)
    by_length: dict[int, list[tuple[int, NDArray[np.float64]]]] = {}
    for i, spec in enumerate(specs):
        try:
            by_length.setdefault(spec.n_contacts, []).append(
                (i, design_angles(spec, setup.material, setup.precompression_N, setup.model)))
        except ValueError as err:
            out[i] = err
    for group in by_length.values():
        n_t = int((setup.duration_s - setup.excitation.end_s) / setup.dt_s) + 1
        chunk = max(1, min(CHUNK, CHUNK_BYTES // (10 * 8 * (group[0][1].size + 1) * max(n_t, 1))))
        for start in range(0, len(group), chunk):
            part = group[start:start + chunk]
            try:
                rows: list[dict[str, float] | ValueError] = list(pulse_metrics(
                    np.array([a for _, a in part]), [specs[i].graded_index for i, _ in part], setup, f_min_hz, f_max_hz))
            except ValueError:  # find the designs that fail, one at a time
                rows = []
                for i, a in part:
                    try:
                        rows.append(pulse_metrics(a[None, :], [specs[i].graded_index], setup, f_min_hz, f_max_hz)[0])
                    except ValueError as err:
                        rows.append(err)
            for (i, _), r in zip(part, rows):
                out[i] = r
    return out


def claim_mismatch(metrics: Mapping[str, float], loc_first: int, loc_last: int, bo_period_s: float,
                   period_weight: float = 0.05) -> float:
    """|first - paper| + |last - paper| + |T/T_paper - 1| / period_weight (particles).

    With the default weight a 5 % period error costs as much as one particle of range.
    """
    return (abs(metrics["loc_first_particle"] - loc_first) + abs(metrics["loc_last_particle"] - loc_last)
            + abs(metrics["bo_period_s"] / bo_period_s - 1.0) / period_weight)


def _first_sentence(err: Exception) -> str:
    """The reason column of an infeasible design: its error up to the first sentence end (a key
    such as designs.<name>.profile keeps its dots)."""
    return str(err).split(". ")[0]


def grid_search(base: DesignSpec, grid: Mapping[str, Sequence[Any]],
                evaluate: Callable[[Sequence[DesignSpec]], Sequence[dict[str, float] | ValueError]]
                ) -> list[dict[str, Any]]:
    """Evaluate ``base`` with every combination of the ``grid`` values (DesignSpec fields).

    ``evaluate`` takes the designs of the grid at once and gives each one's metrics or its
    ValueError (``evaluate_designs``). Returns one row per design: the parameters, then the
    metrics (a design the contact law cannot realise gets ``feasible = 0`` and the reason instead).
    """
    import itertools
    from dataclasses import replace

    keys = list(grid)
    rows: list[dict[str, Any]] = []
    specs: list[DesignSpec] = []
    where: list[int] = []
    for values in itertools.product(*(grid[k] for k in keys)):
        row: dict[str, Any] = dict(zip(keys, values))
        try:
            specs.append(replace(base, **row))
            where.append(len(rows))
        except ValueError as err:
            row["feasible"] = 0
            row["reason"] = _first_sentence(err)
        rows.append(row)
    for i, result in zip(where, evaluate(specs)):
        if isinstance(result, ValueError):
            rows[i]["feasible"] = 0
            rows[i]["reason"] = _first_sentence(result)
        else:
            rows[i].update(result)
            rows[i]["feasible"] = 1
    return rows


def band_edge_gradient(chain: Chain, first_particle: int, last_particle: int) -> float:
    """Mean |f_b(c+1) - f_b(c)| (Hz per unit cell, Eq. 6) over the unit cells whose centre
    particle 2c lies in [first_particle, last_particle] (all cells if fewer than two do).

    In the Wannier-Stark picture the ladder spacing is Delta f ~ |d f_b / d n| per cell, so
    1 / this is the BO period the local-band picture predicts.
    """
    f_b = achieved_band_edges(chain)["f_b_hz"]
    centre = 2 * np.arange(1, f_b.size + 1)
    sel = (centre >= first_particle) & (centre <= last_particle)
    if sel.sum() < 2:
        sel[:] = True
    return float(np.mean(np.abs(np.diff(f_b[sel]))))


@dataclass(frozen=True)
class BlochSettings:
    """The numbers of a scene's Bloch-oscillation analysis (config ``scenes.<scene>.bloch``): the
    energy ``fraction`` defining the localisation range, the BO frequencies searched in the
    energy-centre periodogram (``f_min_hz`` to ``f_max_hz``, Hz) and the ``other_fractions`` whose
    ranges are reported beside it (loc_first_<pct>, loc_last_<pct>)."""

    fraction: float = 0.9
    f_min_hz: float = 100.0
    f_max_hz: float = 3000.0
    other_fractions: tuple[float, ...] = ()

    @classmethod
    def from_config(cls, bloch: Mapping[str, Any]) -> BlochSettings:
        """A scene's ``bloch`` block (numbers as float)."""
        return cls(fraction=float(bloch["fraction"]), f_min_hz=float(bloch["f_min_hz"]),
                   f_max_hz=float(bloch["f_max_hz"]), other_fractions=tuple(float(x) for x in bloch["other_fractions"]))


def bloch_table_row(scene_name: str, chain: Chain, exc: GaussianPulse, sim: Simulation, settings: BlochSettings,
                    design: Mapping[str, Any], claim: Any | None, sim_attrs: Mapping[str, Any]) -> dict[str, Any]:
    """One row of ``results/tables/bloch_oscillations.csv``: the localisation range and BO period of
    the GMSP response ``sim`` of ``chain`` (``analysis.bloch.bo_row`` with ``settings``), the cells
    whose local optical band contains f_c, the f_b gradient over the range (Eq. 6) and its BO period
    1/gradient, beside the paper's Fig. 5 claim (``claim``: a row of data_ref/fig5_claims.csv, or
    None), the design's settings, the chain's smallest angle (deg) and the run's contact model and
    force record (``sim_attrs``)."""
    paper_range = None if claim is None else (int(claim.loc_first_particle), int(claim.loc_last_particle))
    b = settings
    row = {"scene": scene_name, "design": chain.name, "f_c_hz": exc.f_center_hz,
           **bloch.bo_row(chain, exc, sim, bloch.BOWindow(b.fraction, b.f_min_hz, b.f_max_hz),
                          paper_range, b.other_fractions)}
    band = in_band_cells(chain, exc.f_center_hz)
    row["in_band_first_particle"] = float(2 * band.min()) if band.size else np.nan
    row["in_band_last_particle"] = float(2 * band.max()) if band.size else np.nan
    grad = band_edge_gradient(chain, int(row["loc_first_particle"]), int(row["loc_last_particle"]))
    row["f_b_gradient_hz_per_cell"] = grad
    row["bo_period_from_gradient_s"] = 1.0 / grad if grad > 0 else np.nan
    row["paper_loc_first"] = np.nan if claim is None else int(claim.loc_first_particle)
    row["paper_loc_last"] = np.nan if claim is None else int(claim.loc_last_particle)
    row["paper_bo_period_s"] = np.nan if claim is None else float(claim.bo_period_s)
    res = design.get("angle_resolution_deg")
    row["angle_resolution_deg"] = np.nan if res is None else float(res)
    row["graded_contacts"] = design.get("graded_contacts", "")
    row["min_angle_deg"] = float(np.min(chain.angles_deg))
    row["model_contact"] = sim_attrs.get("model_contact", "")
    row["max_transmitted_force_N"] = float(sim_attrs.get("max_transmitted_force_N", np.nan))
    row["min_relative_compression"] = float(sim_attrs.get("min_relative_compression", np.nan))
    return row


def design_search_table(name: str, cfg: Mapping[str, Any], material: Material, precompression_N: float,
                        boundary: Boundary, damping_tau_s: float, eccentricity: Eccentricity,
                        claim: Any | None = None) -> pd.DataFrame:
    """The grid search of a design (``cfg``: its ``designs.<name>`` settings, ``cfg["search"]``
    the grid): localisation range and BO period of every design on the linearised chain
    (:func:`evaluate_designs`) and, when the paper states a claim for it (``claim``: a row of
    data_ref/fig5_claims.csv), each feasible design's mismatch to that claim."""
    s = cfg["search"]
    axes = search_axes(s, cfg["profile"])
    # the base design: the config's fixed keys; the searched ones (set by every grid point) start at the grid's first
    base = DesignSpec.from_config(name, {**{k: v for k, v in cfg.items() if k != "angle_resolution_deg"},
                                         **{k: v[0] for k, v in axes.items()}})
    setup = ChainSetup.from_search(s, material, precompression_N, boundary, damping_tau_s, eccentricity)
    exc = setup.excitation
    rows = pd.DataFrame(grid_search(base, axes, functools.partial(evaluate_designs, setup=setup)))
    if not (rows["feasible"] == 1).any():
        raise ValueError(f"designs.{name}.search: none of the {len(rows)} designs of the grid is feasible "
                         "(every one failed to build or gave no localisation). Fix: widen the grid of "
                         f"designs.{name}.search or check its f_b ranges against the chain's band edges.")
    if claim is not None:
        ok = rows["feasible"] == 1
        rows["mismatch"] = np.nan
        rows.loc[ok, "mismatch"] = [claim_mismatch(r, int(claim.loc_first_particle), int(claim.loc_last_particle),
                                                   float(claim.bo_period_s)) for _, r in rows[ok].iterrows()]
    if "soft_angle_deg" not in rows:
        rows["soft_angle_deg"] = base.soft_angle_deg
    rows.insert(0, "design", name)
    rows.insert(1, "profile", base.profile)
    rows["f_center_hz"] = exc.f_center_hz
    return rows
