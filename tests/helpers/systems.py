"""Random valid user systems for the property test of the error estimate
(tests/unit/integrate/test_error_estimate_property.py): material, chain length, F0 over six
decades, angles, end springs, chirp or GMSP, drive amplitude (from linear to open contacts),
duration, damping, contact model, method, tolerance and accuracy target, drawn from a seeded
``numpy.random.Generator`` (reproducible: the same seed draws the same systems)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granular_wsl.integrate import Solver
from granular_wsl.physics import Boundary, Chirp, GaussianPulse, Material, Model, build_chain, max_frequency_hz
from granular_wsl.physics.chain import Chain
from granular_wsl.physics.excitation import Excitation, drive_max_frequency_hz

#: (name, density kg/m^3, Young's modulus Pa, Poisson ratio): handbook values
MATERIALS = (("fused quartz", 2187.0, 7.2e10, 0.17), ("steel", 7850.0, 2.0e11, 0.29),
             ("aluminium", 2700.0, 7.0e10, 0.33), ("brass", 8500.0, 1.0e11, 0.34),
             ("soda-lime glass", 2500.0, 6.3e10, 0.23), ("PTFE", 2200.0, 5.0e8, 0.46))
#: a valid system keeps the static Hertz overlap below this fraction of the radius (small-strain Hertz)
MAX_OVERLAP_FRACTION = 0.02


@dataclass(frozen=True)
class System:
    chain: Chain
    exc: Excitation
    model: Model
    solver: Solver
    duration_s: float
    description: str


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _nice(x: float) -> float:
    """x rounded down to 1, 2 or 5 times a power of ten (a sampling step a user would type)."""
    e = math.floor(math.log10(x))
    return max(m * 10.0**e for m in (1, 2, 5) if m * 10.0**e <= x)


def random_system(rng: np.random.Generator, max_particles: int = 200, max_duration_s: float = 10e-3,
                  methods: tuple[str, ...] = ("dop853-numba", "auto", "radau-numba", "yoshida4", "verlet"),
                  scipy_methods: tuple[str, ...] = ("DOP853", "RK45"), scipy_max_particles: int = 12) -> System:
    """One random valid system (module docstring); SciPy methods only on chains of at most
    ``scipy_max_particles`` (their Python right-hand side is slow)."""
    name, rho, E, nu = MATERIALS[rng.integers(len(MATERIALS))]
    radius = _log_uniform(rng, 4e-3, 12e-3)
    mat = Material(density=rho, youngs_modulus=E, poisson_ratio=nu, radius=radius, height=radius * rng.uniform(1, 3))
    n = int(round(_log_uniform(rng, 3, max_particles)))
    if rng.random() < 0.5:  # the paper's pattern: 90 deg between tilted contacts
        theta = rng.uniform(5, 60)
        angles = [90.0 if j % 2 == 0 else theta + rng.uniform(-3, 3) for j in range(n - 1)]
    else:
        angles = list(rng.uniform(5, 90, n - 1))
    ends = Boundary(k_actuator=1.0, k_wall=1.0)
    while True:  # F0 over six decades, within the small-strain Hertz domain
        f0 = _log_uniform(rng, 1e-2, 1e4)
        chain = build_chain("random", angles, mat, f0, ends)
        if chain.delta.max() <= MAX_OVERLAP_FRACTION * radius:
            break
    k = float(np.median(chain.k))
    chain = chain.with_(k_actuator=k * _log_uniform(rng, 0.3, 10), k_wall=k * _log_uniform(rng, 0.3, 10))
    f_max = max_frequency_hz(chain)
    duration = _log_uniform(rng, 0.5e-3, max_duration_s)
    amp = float(chain.delta.min()) * _log_uniform(rng, 1e-5, 2.0)
    if rng.random() < 0.5:
        f1, f2 = sorted(rng.uniform(0.1, 1.2, 2) * f_max)
        sweep = duration * rng.uniform(0.5, 1.0)
        exc: Excitation = Chirp(amp, f1, f2, sweep, rng.uniform(0, 0.2) * sweep)
        drive = f"chirp {f1:.3g}-{f2:.3g} Hz over {sweep:.3g} s"
    else:
        fc = rng.uniform(0.3, 1.0) * f_max
        fwhm = min(rng.uniform(3, 15) / fc, duration / 4.5)
        exc = GaussianPulse(amp, fc, fwhm)
        drive = f"GMSP {fc:.3g} Hz, FWHM {fwhm:.3g} s"
    dt = _nice(min(1e-6, 0.1 / max(f_max, drive_max_frequency_hz(exc))))
    undamped = rng.random() < 0.25
    model = Model("linear" if rng.random() < 0.15 else "hertz", None if undamped else 12.5e-3 * _log_uniform(rng, 0.1, 10))
    choice = [m for m in methods if undamped or m not in ("verlet", "yoshida4")]
    if n <= scipy_max_particles:
        choice += list(scipy_methods)
    method = str(choice[rng.integers(len(choice))])
    rtol = _log_uniform(rng, 1e-11, 1e-5)
    target = 1e-6 if rng.random() < 0.5 else _log_uniform(rng, 1e-8, 1e-3)
    fixed = dt / int(rng.integers(1, 9)) if method in ("verlet", "yoshida4") else None
    solver = Solver(method, rtol, rtol, dt, fixed_step_s=fixed, max_rel_error=target)
    desc = (f"{name} R={radius * 1e3:.3g} mm, N={n}, F0={f0:.3g} N, k_a/k={chain.k_actuator / k:.2g}, "
            f"k_e/k={chain.k_wall / k:.2g}, {drive}, A={amp:.3g} m ({amp / chain.delta.min():.2g} delta_min), "
            f"T={duration:.3g} s, dt={dt:g} s, {model.contact}, tau={model.damping_tau_s}, {method} rtol={rtol:.2g}"
            + (f" h={fixed:.3g}" if fixed else "") + f", target {target:.2g}")
    return System(chain, exc, model, solver, duration, desc)
