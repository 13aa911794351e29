"""Hertz contact of two crossed cylinders: paper Eqs. (1)-(2) and the linearised stiffness.

Conventions (see docs/paper_notes.md 2-4):

* alpha is the angle between the axes of two neighbouring cylinders, in (0, 90] degrees.
* The contact ellipse has semi-major axis r1 and semi-minor axis r2. The paper's
  approximation reads ``r2/r1 = ((1 + cos a)/(1 - cos a))^(-2/3)`` (the text prints r1/r2,
  a misprint: that ratio would exceed one's reciprocal and make the eccentricity imaginary).
  The exact ratio solves Johnson's equation B/A = [(r1/r2)^2 E(e) - K(e)] / [K(e) - E(e)]
  with A = (1 - cos a)/(2R), B = (1 + cos a)/(2R) (Johnson, *Contact Mechanics*, Sec. 4.2).
* K and E take the parameter m = e^2 (SciPy's convention), not the modulus e.

Numerics: both brackets of Eq. (2) vanish like m as alpha -> 90 deg, so evaluating them as
printed loses every digit there. With Carlson's symmetric integral R_D they factor exactly:

    (r1/r2)^2 E - K = (m/3) R_D(0, 1, 1-m),      K - E = (m/3) R_D(0, 1-m, 1),

so the curly bracket of Eq. (2) equals (4/(3 pi)) sqrt(R_D(0,1,1-m) R_D(0,1-m,1)), which is
finite and smooth at m = 0, where it equals 1: beta(90 deg) is the Hertz sphere value
2E sqrt(R) / (3 (1 - nu^2)). The same factorisation turns Johnson's equation into
B/A = R_D(0,1,1-m) / R_D(0,1-m,1), solved by a bracketing root finder.
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
import scipy
from numpy.typing import ArrayLike, NDArray

from .params import Material

Eccentricity = Literal["approx", "exact"]
ECCENTRICITY_MODELS: tuple[str, ...] = ("approx", "exact")


#: smallest contact angle accepted, deg: below ~9.2e-5 deg the eccentricity parameter m rounds to
#: 1 in double precision and Eq. (2) has no finite value (1e-3 deg leaves a margin of ten)
MIN_ANGLE_DEG = 1e-3


def check_angle(alpha_deg: float, *, key: str = "contact angle") -> float:
    """Return alpha as float or raise: the model holds for alpha in (0, 90] degrees, and Eq. (2)
    is evaluable in double precision for alpha >= MIN_ANGLE_DEG."""
    a = float(alpha_deg)
    if not (math.isfinite(a) and MIN_ANGLE_DEG <= a <= 90.0):
        raise ValueError(
            f"{key} must lie in [{MIN_ANGLE_DEG:g}, 90] degrees (0 is a line contact, where the point-contact "
            f"law of Eq. (2) diverges, and below {MIN_ANGLE_DEG:g} deg it cannot be evaluated in double "
            f"precision; angles beyond 90 repeat by symmetry), got {alpha_deg!r}"
        )
    return a


def curvature_ratio(alpha_deg: float) -> float:
    """B/A = (1 + cos a)/(1 - cos a) >= 1, the ratio of principal relative curvatures."""
    c = math.cos(math.radians(check_angle(alpha_deg)))
    return (1.0 + c) / (1.0 - c)


def eccentricity_parameter(alpha_deg: float, model: Eccentricity = "approx") -> float:
    """Squared eccentricity m = e^2 = 1 - (r2/r1)^2 of the contact ellipse.

    ``approx``: the paper's r2/r1 = (B/A)^(-2/3) (docs/paper_notes.md 2), evaluated with log1p/expm1
    so that m keeps full relative precision as alpha -> 90 deg.
    ``exact``: the root of Johnson's equation B/A = R_D(0,1,1-m) / R_D(0,1-m,1).
    """
    a = check_angle(alpha_deg)
    c = math.cos(math.radians(a))
    if a == 90.0 or c <= 0.0:
        return 0.0
    # log(B/A) = log1p(c) - log1p(-c), accurate for small c
    log_ratio = math.log1p(c) - math.log1p(-c)
    if model == "approx":
        return -math.expm1(-(4.0 / 3.0) * log_ratio)
    if model == "exact":
        target = math.exp(log_ratio)

        def residual(m: float) -> float:
            return float(scipy.special.elliprd(0.0, 1.0, 1.0 - m) / scipy.special.elliprd(0.0, 1.0 - m, 1.0)) - target

        # residual(0) = 1 - target < 0, residual -> +inf as m -> 1: a bracket always exists.
        hi = 1.0 - 1e-16
        if residual(hi) <= 0.0:
            return hi
        return scipy.optimize.brentq(residual, 0.0, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    raise ValueError(f"eccentricity model must be one of {ECCENTRICITY_MODELS}, got {model!r}")


def axis_ratio(alpha_deg: float, model: Eccentricity = "approx") -> float:
    """r1/r2 >= 1, semi-major over semi-minor axis of the contact ellipse."""
    return 1.0 / math.sqrt(1.0 - eccentricity_parameter(alpha_deg, model))


def hertz_beta(alpha_deg: float, material: Material, model: Eccentricity = "approx") -> float:
    """Hertz coefficient beta(alpha) of Eq. (2), in N/m^1.5, so that F = beta z^(3/2) (Eq. 1).

        beta = 2E/(3(1-nu^2)) sqrt(R / sin a) [2K/pi]^(-3/2)
               { 4/(pi m) sqrt([(r1/r2)^2 E - K][K - E]) }^(1/2)

    evaluated in the cancellation-free Carlson form of the module docstring.
    """
    a = check_angle(alpha_deg)
    m = eccentricity_parameter(a, model)
    sin_a = 1.0 if a == 90.0 else math.sin(math.radians(a))
    brace = 4.0 / (3.0 * math.pi) * math.sqrt(
        float(scipy.special.elliprd(0.0, 1.0, 1.0 - m)) * float(scipy.special.elliprd(0.0, 1.0 - m, 1.0))
    )
    k_term = (2.0 / math.pi * float(scipy.special.ellipk(m))) ** -1.5
    return material.hertz_prefactor * math.sqrt(material.radius / sin_a) * k_term * math.sqrt(brace)


def hertz_beta_array(alpha_deg: ArrayLike, material: Material, model: Eccentricity = "approx") -> NDArray[np.float64]:
    """``hertz_beta`` of every angle of an array (any shape), with the same bits.

    For ``approx`` the scalar steps of ``hertz_beta`` (the ``math`` functions, in its order) run
    over the flattened angles and SciPy's Carlson integrals over the whole array at once, about
    4x faster than a loop of ``hertz_beta``; ``exact`` solves Johnson's equation per angle (a
    loop of ``hertz_beta``). Identical to ``hertz_beta`` element by element (tested)."""
    a = np.asarray(alpha_deg, dtype=float)
    flat = a.ravel().tolist()
    bad = [i for i, x in enumerate(flat) if not (math.isfinite(x) and MIN_ANGLE_DEG <= x <= 90.0)]
    if bad:
        where = tuple(int(i) for i in np.unravel_index(bad[0], a.shape))
        check_angle(flat[bad[0]], key=f"contact angle {list(where)} of the array")
    if model == "exact":
        return np.array([hertz_beta(x, material, model) for x in flat], dtype=float).reshape(a.shape)
    if model != "approx":
        raise ValueError(f"eccentricity model must be one of {ECCENTRICITY_MODELS}, got {model!r}")
    cos = [math.cos(math.radians(x)) for x in flat]
    m = np.array([0.0 if (x == 90.0 or c <= 0.0) else -math.expm1(-(4.0 / 3.0) * (math.log1p(c) - math.log1p(-c)))
                  for x, c in zip(flat, cos)])
    sin_a = np.array([1.0 if x == 90.0 else math.sin(math.radians(x)) for x in flat])
    brace = 4.0 / (3.0 * math.pi) * np.sqrt(scipy.special.elliprd(0.0, 1.0, 1.0 - m)
                                            * scipy.special.elliprd(0.0, 1.0 - m, 1.0))
    k_term = np.array([x ** -1.5 for x in (2.0 / math.pi * scipy.special.ellipk(m)).tolist()])
    beta = material.hertz_prefactor * np.sqrt(material.radius / sin_a) * k_term * np.sqrt(brace)
    return beta.reshape(a.shape)


def hertz_beta_sphere(material: Material) -> float:
    """beta at alpha = 90 deg: Hertz sphere-on-flat with radius R (docs/paper_notes.md 4)."""
    return material.hertz_prefactor * math.sqrt(material.radius)


def static_overlap(beta: ArrayLike, precompression_N: float) -> NDArray[np.float64]:
    """Static overlap delta = (F0 / beta)^(2/3) from F0 = beta delta^(3/2) (Eq. 1), in m."""
    _check_force(precompression_N)
    return (precompression_N / np.asarray(beta, dtype=float)) ** (2.0 / 3.0)


def linear_stiffness(beta: ArrayLike, precompression_N: float) -> NDArray[np.float64]:
    """Linearised contact stiffness k = dF/dz at z = delta, in N/m (text after Eq. 5).

    k = 3/2 beta delta^(1/2) = 3/2 beta^(2/3) F0^(1/3). The paper prints beta^(1/2); that is a
    misprint (docs/paper_notes.md 1): it is not even dimensionally consistent.
    """
    _check_force(precompression_N)
    return 1.5 * np.asarray(beta, dtype=float) ** (2.0 / 3.0) * precompression_N ** (1.0 / 3.0)


def contact_law_table(alphas_deg: ArrayLike, material: Material, precompression_N: float,
                      model: Eccentricity = "approx") -> dict[str, NDArray[np.float64]]:
    """Columns of ``results/tables/contact_law.csv``: beta and k for each alpha, both models.

    Keys: alpha_deg, beta (the chosen ``model``), k_N_per_m, axis_ratio (r1/r2, approx),
    eccentricity (approx), axis_ratio_exact, eccentricity_exact, beta_exact, beta_approx,
    beta_rel_diff (exact/approx - 1).
    """
    alphas = np.asarray(alphas_deg, dtype=float)
    out: dict[str, NDArray[np.float64]] = {"alpha_deg": alphas}
    for tag in ECCENTRICITY_MODELS:
        m = np.array([eccentricity_parameter(a, tag) for a in alphas])  # type: ignore[arg-type]
        out[f"beta_{tag}"] = np.array([hertz_beta(a, material, tag) for a in alphas])  # type: ignore[arg-type]
        out[f"axis_ratio_{tag}"] = 1.0 / np.sqrt(1.0 - m)
        out[f"eccentricity_{tag}"] = np.sqrt(m)
    out["beta"] = out[f"beta_{model}"]
    out["k_N_per_m"] = linear_stiffness(out["beta"], precompression_N)
    out["axis_ratio"] = out[f"axis_ratio_{model}"]
    out["eccentricity"] = out[f"eccentricity_{model}"]
    out["beta_rel_diff"] = out["beta_exact"] / out["beta_approx"] - 1.0
    return out


#: Hertz theory treats each body as a half-space: the contact must stay small against the radius.
#: The static overlap may be at most this fraction of R (then the contact semi-axes, ~sqrt(R delta),
#: stay below ~0.1 R). Paper chain: delta / R = 2.4e-4 (5 deg) to 8.5e-4 (90 deg) at F0 = 100 N.
MAX_OVERLAP_RADIUS_FRACTION = 0.01


def effective_modulus(material: Material) -> float:
    """E* = E / (2 (1 - nu^2)) of two identical bodies, 1/E* = 2 (1 - nu^2)/E (Johnson, Sec. 3.9), Pa."""
    return material.youngs_modulus / (2.0 * (1.0 - material.poisson_ratio**2))


def contact_ellipse_axes(alpha_deg: float, material: Material, force_N: float,
                         model: Eccentricity = "approx") -> tuple[float, float]:
    """(r1, r2): semi-major and semi-minor axes of the Hertz contact ellipse of Eq. (2) under the
    normal force F, in m.

    Hertz's pressure sqrt(1 - x^2/r1^2 - y^2/r2^2) on the ellipse of squared eccentricity m gives
    (Johnson, *Contact Mechanics*, Sec. 3.9) A = (p0/E*) r2 (K - E) / (m r1^2),
    B = (p0/E*) r2 ((r1/r2)^2 E - K) / (m r1^2) and F = (2/3) pi p0 r1 r2. Eq. (2) takes the
    geometric mean of the two curvature relations (the square root of the product of its two
    brackets); with sqrt(A B) = sin(a) / (2R) and Carlson's R_D (module docstring) this reads

        r1^3 = F R sqrt(R_D(0, 1-m, 1) R_D(0, 1, 1-m)) / (pi E* sin a),      r2 = r1 sqrt(1 - m),

    the overlap then being delta = 3 F K(m) / (2 pi E* r1) = (F / beta)^(2/3) (Eq. 1). At 90 deg
    (m = 0) r1 = r2 = (3 F R / (4 E*))^(1/3), the Hertz circle of a sphere on a flat.
    """
    a = check_angle(alpha_deg)
    _check_force(force_N)
    m = eccentricity_parameter(a, model)
    sin_a = 1.0 if a == 90.0 else math.sin(math.radians(a))
    rd = math.sqrt(float(scipy.special.elliprd(0.0, 1.0 - m, 1.0)) * float(scipy.special.elliprd(0.0, 1.0, 1.0 - m)))
    r1 = (force_N * material.radius * rd / (math.pi * effective_modulus(material) * sin_a)) ** (1.0 / 3.0)
    return r1, r1 * math.sqrt(1.0 - m)


def min_valid_angle_deg(material: Material, force_N: float, model: Eccentricity = "approx") -> float:
    """Smallest contact angle whose Hertz ellipse (:func:`contact_ellipse_axes`) fits on the cylinder
    at the force F: its major axis 2 r1 no longer than the cylinder height H, deg. Below it the
    point-contact law of Eq. (2) describes a contact longer than the cylinder (at F0 = 100 N on the
    paper's quartz cylinders, ~1.2 deg). Returns 90.0 when even the 90 deg contact is too long
    (no angle is valid) and MIN_ANGLE_DEG when every evaluable angle fits.
    r1 falls monotonically with the angle, so the bound is the root of 2 r1(a) = H."""
    def excess(log_a: float) -> float:
        return 2.0 * contact_ellipse_axes(math.exp(log_a), material, force_N, model)[0] / material.height - 1.0

    lo, hi = math.log(MIN_ANGLE_DEG), math.log(90.0)
    if excess(hi) >= 0.0:
        return 90.0
    if excess(lo) <= 0.0:
        return MIN_ANGLE_DEG
    return math.exp(scipy.optimize.brentq(excess, lo, hi, xtol=1e-10))


def hertz_validity_problems(angles_deg: ArrayLike, material: Material, precompression_N: float,
                            model: Eccentricity = "approx", where: str = "chain") -> list[str]:
    """Why Eq. (1)-(2) do not hold for these contacts at the static force F0, one sentence per
    reason (empty when they hold): a static overlap above MAX_OVERLAP_RADIUS_FRACTION of the radius,
    or a contact ellipse longer than the cylinder height (an angle below :func:`min_valid_angle_deg`).
    ``where`` names the chain or scene in the sentences."""
    _check_force(precompression_N)
    angles = np.asarray(angles_deg, dtype=float)
    out: list[str] = []
    limit = MAX_OVERLAP_RADIUS_FRACTION * material.radius
    beta = {float(a): hertz_beta(float(a), material, model) for a in np.unique(angles)}
    worst = max(beta, key=lambda a: float(static_overlap(beta[a], precompression_N)))
    delta = float(static_overlap(beta[worst], precompression_N))
    if delta > limit:
        f_max = min(beta.values()) * limit**1.5
        out.append(f"{where}: the static overlap at F0 = {precompression_N:g} N is {delta:.3g} m at {worst:g} deg, "
                   f"{delta / material.radius:.3g} of the radius R = {material.radius:g} m; Hertz contact (Eq. 1-2) "
                   f"needs delta <= {MAX_OVERLAP_RADIUS_FRACTION:g} R. Fix: lower precompression_N to <= {f_max:.3g} N, "
                   "or check material.radius and material.youngs_modulus.")
    a_min = float(np.min(angles))
    r1, _ = contact_ellipse_axes(a_min, material, precompression_N, model)
    if 2.0 * r1 > material.height:
        bound = min_valid_angle_deg(material, precompression_N, model)
        j = int(np.argmin(angles)) + 1
        f_max = precompression_N * (material.height / (2.0 * r1)) ** 3
        out.append(f"{where}: contact {j} at {a_min:g} deg has a Hertz contact ellipse 2 r1 = {2 * r1:.3g} m long at "
                   f"F0 = {precompression_N:g} N, longer than the cylinder height H = {material.height:g} m: Eq. (2) "
                   f"holds for angles >= {bound:.3g} deg here. Fix: raise the angle to >= {bound:.3g} deg, or lower "
                   f"precompression_N to <= {f_max:.3g} N.")
    return out


def _check_force(precompression_N: float) -> None:
    if not (math.isfinite(precompression_N) and precompression_N > 0):
        raise ValueError(f"precompression_N must be positive and finite, got {precompression_N!r}")
