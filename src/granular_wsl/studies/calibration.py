"""Calibration: fit physical parameters of the linearised chain to measured WSL frequencies.

The paper's experiment finds WSL1-3 at 22.80 / 19.60 / 17.20 kHz against its numerical
20.42 / 18.26 / 15.79 kHz, up-shifts of 11.66 / 7.34 / 8.93 %, and names three suspects
(Sec. IV A): (1) the material constants, (2) the contact-law exponent, (3) viscoelastic
stiffening. Each is a parameter of the linearised model (Eq. 5) here:

* ``youngs_modulus`` E (Pa): beta_j is proportional to E (Eq. 2), so k_j ~ E^(2/3) and, were
  the boundary springs to follow, every frequency would scale as E^(1/3). k_a, k_e do not
  follow, so the WSLs near the actuator move slightly less (``sensitivities``).
* ``exponent`` n: contact j follows F_j = beta_j delta_ref^(3/2 - n) z^n, the law of
  Eq. (1) with exponent n and its prefactor matched to Hertz at delta_ref = (F0 / beta(90 deg))^(2/3), the static overlap of
  the 90 deg contacts. Then k_j = n F0 / delta_ref (beta_j / beta_90)^(1/n): n changes
  both the overall stiffness (n / 1.5) and the contrast between contact angles. This is a
  phenomenological extension: Eq. (2) is derived for n = 3/2 only.
* ``stiffening`` s: dynamic contact stiffness s k_j (a frequency-independent storage-modulus
  gain of the contacts; boundary springs unchanged).
* ``k_actuator``, ``k_wall`` (N/m): the boundary springs of Eqs. (6a)/(6b).

E and s enter the linear model only through s E^(2/3): they cannot be told apart by
frequencies, and fitting both at once is refused (``DEGENERATE``).

Fit: ``scipy.optimize.least_squares`` on r_i = (f_model,i - f_measured,i) / sigma_i, with
positive parameters fitted as log(p / p_nominal). Covariance from the Jacobian at the
solution, C = (J^T J)^-1, inflated by the reduced chi^2 when it exceeds 1 and dof > 0
(the residuals then say the sigmas were too small); p-value of chi^2 with dof = m - p.
WSLs are followed by mode-shape overlap (``analysis.wsl_tracking.track_wsl``) against the nominal chain.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Sequence

import numpy as np
import scipy
from numpy.typing import NDArray

from ..analysis.wsl_tracking import WSLReference, track_wsl, wsl_reference
from ..physics.chain import Chain, chain_from_table
from ..physics.contact import Eccentricity, hertz_beta_array
from ..physics.gravity import stiffness_equivalent_chain
from ..physics.linear import eigenmodes
from ..physics.params import Boundary, Material

PARAMETERS: tuple[str, ...] = ("youngs_modulus", "exponent", "stiffening", "k_actuator", "k_wall")
LOG_PARAMETERS = frozenset({"youngs_modulus", "stiffening", "k_actuator", "k_wall"})
DEGENERATE = (frozenset({"youngs_modulus", "stiffening"}),)
UNITS = {"youngs_modulus": "Pa", "exponent": "1", "stiffening": "1", "k_actuator": "N/m", "k_wall": "N/m"}


@dataclass(frozen=True)
class ChainModel:
    """What the forward model needs besides the fitted parameters."""

    angles_deg: tuple[float, ...]
    material: Material
    precompression_N: float
    boundary: Boundary
    eccentricity: Eccentricity = "approx"

    def nominal(self) -> dict[str, float]:
        return {"youngs_modulus": self.material.youngs_modulus, "exponent": 1.5, "stiffening": 1.0,
                "k_actuator": self.boundary.k_actuator, "k_wall": self.boundary.k_wall}


def check_parameters(params: Mapping[str, float]) -> None:
    for k, v in params.items():
        if k not in PARAMETERS:
            raise ValueError(f"calibration parameter {k!r} is unknown; choose from {list(PARAMETERS)}")
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"calibration parameter {k} must be positive and finite, got {v!r}")


@functools.lru_cache(maxsize=64)
def _betas(angles_deg: tuple[float, ...], material: Material, model: Eccentricity) -> NDArray[np.float64]:
    """beta of Eq. (2) at every contact angle and, last, at 90 deg (``contact.hertz_beta_array``:
    the bits of ``build_chain``), remembered: of the fitted parameters only E changes them."""
    beta = hertz_beta_array(np.array(angles_deg + (90.0,)), material, model)
    beta.flags.writeable = False  # shared by the chains built from it
    return beta


def forward_chain(model: ChainModel, params: Mapping[str, float]) -> Chain:
    """The linearised chain at ``params`` (missing keys: nominal), see the module docstring."""
    p = {**model.nominal(), **params}
    check_parameters(p)
    mat = replace(model.material, youngs_modulus=float(p["youngs_modulus"]))
    bnd = Boundary(k_actuator=float(p["k_actuator"]), k_wall=float(p["k_wall"]))
    beta = _betas(tuple(float(a) for a in model.angles_deg), mat, model.eccentricity)
    chain = chain_from_table("calibrated", model.angles_deg, beta[:-1], mat.mass, model.precompression_N, bnd)
    n = float(p["exponent"])
    F0 = model.precompression_N
    beta90 = float(beta[-1])
    delta_ref = (F0 / beta90) ** (2.0 / 3.0)
    k = n * F0 / delta_ref * (chain.beta / beta90) ** (1.0 / n) * float(p["stiffening"])
    return stiffness_equivalent_chain(chain, k, name="calibrated")


def wsl_frequencies(model: ChainModel, params: Mapping[str, float], ref: WSLReference,
                    observable: str = "wsl") -> NDArray[np.float64]:
    """Model frequencies (Hz): the tracked WSLs (``observable='wsl'``) or all eigenfrequencies ('all')."""
    modes = eigenmodes(forward_chain(model, params))
    if observable == "all":
        return modes.freq_hz
    if observable != "wsl":
        raise ValueError(f"calibration observable must be 'wsl' or 'all', got {observable!r}")
    idx, _ = track_wsl(modes, ref)
    return modes.freq_hz[idx]


def sensitivities(model: ChainModel, ref: WSLReference, rel_step: float = 1e-4) -> dict[str, NDArray[np.float64]]:
    """d ln f_WSL / d ln p at the nominal point for every parameter (central differences)."""
    nom = model.nominal()
    out = {}
    for name in PARAMETERS:
        up = wsl_frequencies(model, {name: nom[name] * (1 + rel_step)}, ref)
        dn = wsl_frequencies(model, {name: nom[name] * (1 - rel_step)}, ref)
        out[name] = (np.log(up) - np.log(dn)) / (math.log1p(rel_step) - math.log1p(-rel_step))
    return out


@dataclass
class FitResult:
    names: tuple[str, ...]
    values: NDArray[np.float64]
    std: NDArray[np.float64]
    cov_x: NDArray[np.float64]  # covariance of the internal parameters (log for LOG_PARAMETERS)
    measured_hz: NDArray[np.float64]
    sigma_hz: NDArray[np.float64]
    model_hz: NDArray[np.float64]
    chi2: float
    dof: int
    p_value: float
    inflation: float  # factor applied to (J^T J)^-1
    success: bool
    message: str
    nfev: int
    extra: dict = field(default_factory=dict)

    @property
    def residual_hz(self) -> NDArray[np.float64]:
        return self.model_hz - self.measured_hz


def fit(model: ChainModel, measured_hz: Sequence[float], sigma_hz: Sequence[float] | NDArray[np.float64],
        free: Sequence[str],
        ref: WSLReference, observable: str = "wsl", fixed: Mapping[str, float] | None = None,
        starts: Sequence[Mapping[str, float]] | None = None) -> FitResult:
    """Least-squares fit of the ``free`` parameters to ``measured_hz`` (module docstring).

    ``sigma_hz``: one standard deviation per frequency, or their covariance matrix (Hz^2) for
    correlated errors (e.g. WSLs that share a mis-set contact), whitened by its Cholesky factor.

    The chi^2 surface has local minima (E and n trade off, and sorted eigenfrequencies are
    only piecewise smooth where modes cross), so the fit is started from every point of
    ``starts`` (default :func:`default_starts`) and the lowest chi^2 is kept; ``extra`` records
    how many starts reached it (``n_starts``, ``n_at_best``).
    """
    free = tuple(free)
    if not free:
        raise ValueError("calibration case needs at least one free parameter")
    for name in free:
        if name not in PARAMETERS:
            raise ValueError(f"calibration free parameter {name!r} is unknown; choose from {list(PARAMETERS)}")
    for pair in DEGENERATE:
        if pair <= set(free):
            raise ValueError(f"calibration free parameters {sorted(pair)} are degenerate: the linear model "
                             "depends on them only through stiffening * E^(2/3); free only one of them")
    y = np.asarray(measured_hz, float)
    sig_in = np.asarray(sigma_hz, float)
    if sig_in.ndim == 2:  # a covariance matrix (Hz^2): generalised least squares, r = L^-1 (f - y)
        if sig_in.shape != (y.size, y.size) or not np.allclose(sig_in, sig_in.T):
            raise ValueError(f"calibration covariance must be symmetric {y.size}x{y.size}, got shape {sig_in.shape}")
        chol = np.linalg.cholesky(sig_in)  # raises LinAlgError if not positive definite
        sig = np.sqrt(np.diag(sig_in))
    else:
        chol = None
        sig = sig_in
    if y.shape != sig.shape or np.any(~np.isfinite(sig)) or np.any(sig <= 0):
        raise ValueError(f"calibration needs one positive sigma per measured frequency, got {sigma_hz!r}")
    base = {**model.nominal(), **(fixed or {})}

    def to_params(x: NDArray[np.float64]) -> dict[str, float]:
        p = dict(base)
        for name, xi in zip(free, x):
            p[name] = base[name] * math.exp(xi) if name in LOG_PARAMETERS else float(xi)
        return p

    lower = np.array([-np.inf if n in LOG_PARAMETERS else 0.5 for n in free])  # exponent in [0.5, 5]
    upper = np.array([np.inf if n in LOG_PARAMETERS else 5.0 for n in free])

    def resid(x: NDArray[np.float64]) -> NDArray[np.float64]:
        d = wsl_frequencies(model, to_params(x), ref, observable) - y
        return d / sig if chol is None else np.linalg.solve(chol, d)

    runs = []
    for st in (default_starts(free, base) if starts is None else starts):
        p0 = {**base, **st}
        x0 = np.array([math.log(p0[n] / base[n]) if n in LOG_PARAMETERS else p0[n] for n in free])
        runs.append(scipy.optimize.least_squares(resid, x0, bounds=(lower, upper), method="trf", x_scale="jac",
                                  xtol=1e-12, ftol=1e-12, gtol=1e-12, diff_step=1e-7))
    costs = np.array([r.cost for r in runs])
    res = runs[int(np.argmin(costs))]
    n_at_best = int(np.sum(costs <= res.cost * (1 + 1e-6) + 1e-12))
    J = res.jac
    m, k = y.size, len(free)
    dof = m - k
    chi2 = float(np.sum(res.fun**2))
    u, s, vt = np.linalg.svd(J, full_matrices=False)
    if s.min() <= s.max() * 1e-10:
        raise ValueError(f"calibration free parameters {list(free)} are not identifiable from these "
                         f"{m} frequencies (Jacobian singular values {s})")
    cov = (vt.T / s**2) @ vt
    inflation = max(1.0, chi2 / dof) if dof > 0 else 1.0
    cov *= inflation
    p = to_params(res.x)
    values = np.array([p[n] for n in free])
    sx = np.sqrt(np.diag(cov))
    std = np.array([values[i] * sx[i] if n in LOG_PARAMETERS else sx[i] for i, n in enumerate(free)])
    model_hz = wsl_frequencies(model, p, ref, observable)
    return FitResult(names=free, values=values, std=std, cov_x=cov, measured_hz=y, sigma_hz=sig,
                     model_hz=model_hz, chi2=chi2, dof=dof,
                     p_value=float(scipy.stats.chi2.sf(chi2, dof)) if dof > 0 else math.nan,
                     inflation=inflation, success=bool(res.success), message=str(res.message),
                     nfev=int(sum(r.nfev for r in runs)),
                     extra={"n_starts": len(runs), "n_at_best": n_at_best})


def default_starts(free: Sequence[str], base: Mapping[str, float]) -> list[dict[str, float]]:
    """Start grid: E or s at 0.9, 1.0, 1.1 x nominal, n at 1.0 ... 2.0; boundaries at nominal."""
    axes: list[list[tuple[str, float]]] = []
    for name in free:
        if name in ("youngs_modulus", "stiffening"):
            axes.append([(name, base[name] * f) for f in (0.9, 1.0, 1.1)])
        elif name == "exponent":
            axes.append([(name, n) for n in (1.0, 1.25, 1.5, 1.75, 2.0)])
    starts: list[dict[str, float]] = [{}]
    for ax in axes:
        starts = [{**s, name: v} for s in starts for name, v in ax]
    return starts


def synthetic_measurement(model: ChainModel, truth: Mapping[str, float], ref: WSLReference,
                          sigma_hz: float, seed: int, observable: str = "wsl") -> NDArray[np.float64]:
    """Frequencies of the chain at ``truth`` plus seeded Gaussian noise of ``sigma_hz``."""
    f = wsl_frequencies(model, truth, ref, observable)
    rng = np.random.default_rng(int(seed))
    return f + rng.normal(0.0, sigma_hz, size=f.size)


def reference_for(model: ChainModel) -> WSLReference:
    """WSL reference of the nominal model chain (the targets of ``track_wsl``)."""
    return wsl_reference(forward_chain(model, {}))



def result_rows(case: str, data: str, sigma_model: str, res: FitResult, model: ChainModel,
                labels: Sequence[str], truth: Mapping[str, float] | None = None,
                alpha: float = 0.05) -> tuple[list[dict], list[dict]]:
    """Tidy rows for ``results/tables/calibration.csv`` (one per fitted parameter) and
    ``calibration_residuals.csv`` (one per observable). ``verdict``: for synthetic cases
    'recovered' when every |z| = |fit - truth| / std < 3; for data, 'consistent' when the
    chi^2 p-value exceeds ``alpha`` ('exact' with no degrees of freedom left), else 'rejected'."""
    nom = model.nominal()
    if truth is not None:
        z = [(v - truth[n]) / s if s > 0 else math.inf for n, v, s in zip(res.names, res.values, res.std)]
        verdict = "recovered" if all(abs(x) < 3 for x in z) else "not recovered"
    else:
        z = [math.nan] * len(res.names)
        verdict = "exact (dof 0)" if res.dof == 0 else ("consistent" if res.p_value > alpha else "rejected")
    common = {"case": case, "data": data, "sigma_model": sigma_model, "chi2": res.chi2, "dof": res.dof,
              "p_value": res.p_value, "sigma_inflation": res.inflation, "n_starts": res.extra.get("n_starts"),
              "n_starts_at_best": res.extra.get("n_at_best"), "verdict": verdict}
    params = [{**common, "parameter": n, "unit": UNITS[n], "nominal": nom[n], "fitted": v, "std": s,
               "rel_change": v / nom[n] - 1.0, "truth": (truth or {}).get(n, math.nan), "z_truth": zz}
              for n, v, s, zz in zip(res.names, res.values, res.std, z)]
    obs = list(labels) if len(labels) == res.measured_hz.size else [f"mode{i + 1}" for i in range(res.measured_hz.size)]
    resid = [{"case": case, "data": data, "sigma_model": sigma_model, "observable": o, "measured_hz": y,
              "model_hz": f, "residual_hz": f - y, "sigma_hz": s, "normalised_residual": (f - y) / s}
             for o, y, f, s in zip(obs, res.measured_hz, res.model_hz, res.sigma_hz)]
    return params, resid


@dataclass
class CalibrationStudy:
    """Everything the calibration rule writes: fitted-parameter rows, residual rows, the
    sensitivity rows d ln f / d ln p, and what the figure shows (labels, nominal and measured
    WSL frequencies, their sigma and each hypothesis' model frequencies with its p-value)."""

    rows: list[dict]
    residuals: list[dict]
    sensitivity_rows: list[dict]
    labels: list[str]
    nominal_hz: NDArray[np.float64]
    measured_hz: NDArray[np.float64]
    sigma_hz: NDArray[np.float64]
    fits: list[tuple[str, NDArray[np.float64], float]] = field(default_factory=list)


def calibration_study(model: ChainModel, measured_hz: Mapping[str, float], angle_covariance_hz2: NDArray[np.float64],
                      cfg: Mapping) -> CalibrationStudy:
    """The calibration of ``cfg`` (the config's ``calibration`` section): first the synthetic
    recovery cases (``synthetic.cases``: data made with known parameters plus noise, fitted
    back), then the experimental WSLs (``measured_hz``: label -> Hz) under each hypothesis of
    ``experiment.hypotheses`` with three noise models: the angle-tolerance covariance
    (``angle_covariance_hz2``, from the angle sweep) plus a reading floor, its diagonal plus the
    floor, and the floor alone."""
    ref = reference_for(model)
    labels = list(ref.labels)
    rows: list[dict] = []
    resid: list[dict] = []
    syn = cfg["synthetic"]
    for case in syn["cases"]:
        y = synthetic_measurement(model, case["truth"], ref, float(syn["noise_hz"]), int(syn["seed"]),
                                  case["observable"])
        sig = np.full(y.size, max(float(syn["noise_hz"]), 1e-3))
        res = fit(model, y, sig, case["free"], ref, case["observable"],
                  fixed={k: v for k, v in case["truth"].items() if k not in case["free"]})
        p, r = result_rows(case["name"], "synthetic", f"noise {syn['noise_hz']:g} Hz", res, model, labels,
                           case["truth"])
        rows += p
        resid += r
    exp = np.array([float(measured_hz[lab]) for lab in labels])
    hw = float(cfg["angle_half_width_deg"])
    floor = float(cfg["sigma_floor_hz"])
    sigmas = {f"angle cov +-{hw:g} deg + {floor:g} Hz": angle_covariance_hz2 + floor**2 * np.eye(len(labels)),
              f"angle diag +-{hw:g} deg + {floor:g} Hz": np.sqrt(np.diag(angle_covariance_hz2) + floor**2),
              f"{floor:g} Hz floor only": np.full(len(labels), floor)}
    fits = {}
    for hyp in cfg["experiment"]["hypotheses"]:
        for sname, sig in sigmas.items():
            res = fit(model, exp, sig, hyp["free"], ref)
            p, r = result_rows(hyp["name"], "experiment", sname, res, model, labels)
            rows += p
            resid += r
            fits[(hyp["name"], sname)] = res
    sens = sensitivities(model, ref)
    sens_rows = [{"observable": w, "parameter": n, "dlnf_dlnp": float(v[i]), "freq_nominal_hz": float(ref.freq_hz[i])}
                 for n, v in sens.items() for i, w in enumerate(labels)]
    s0 = list(sigmas)[0]
    return CalibrationStudy(rows, resid, sens_rows, labels, ref.freq_hz, exp, np.sqrt(np.diag(sigmas[s0])),
                            [(h["name"], fits[(h["name"], s0)].model_hz, fits[(h["name"], s0)].p_value)
                             for h in cfg["experiment"]["hypotheses"]])
