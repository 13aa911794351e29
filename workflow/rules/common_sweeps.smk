# Getters and parameter spaces of the studies stage (kept apart from the rules, as snakemake
# --lint asks). Used by studies_sweeps.smk.
import pandas as pd
from snakemake.utils import Paramspace

from granular_wsl.studies.angle_errors import batch_indices, n_batches

SWEEPS = config["sweeps"]
_GRID = "full" if SWEEPS["full_size"] else "default"

_ANGLE = SWEEPS["angle_tolerance"][_GRID]
#: jobs per half-width of the angle-tolerance Monte Carlo: ceil(n_samples / batch_size)
ANGLE_BATCHES = n_batches(_ANGLE["n_samples"], _ANGLE["batch_size"])
ANGLE_SPACE = Paramspace(
    pd.DataFrame(
        [{"half_width_deg": float(h), "batch": b} for h in _ANGLE["half_widths_deg"] for b in range(ANGLE_BATCHES)]
    ),
    filename_params="*",
)
_AMP = SWEEPS["amplitude"][_GRID]
AMP_SPACE = Paramspace(
    pd.DataFrame([{"wsl": str(w), "drive": float(d)} for w in _AMP["wsl"] for d in _AMP["drives"]]),
    filename_params="*",
)


STUDIES_ON = SWEEPS["chain"] is not None
CLAIMS_ON = config["claims"]["scene"] is not None


def studies_physics():
    """Everything needed to rebuild the sweeps' chain from its angles (Eq. 2)."""
    if not STUDIES_ON:
        return {}
    own = chain_of(SWEEPS["chain"])
    return {
        "chain": SWEEPS["chain"],
        "angles_deg": list(config["chains"][SWEEPS["chain"]]["angles_deg"]),
        "material": own["material"],
        "precompression_N": own["precompression_N"],
        "boundary": own["boundary"],
        "eccentricity": own["eccentricity"],
        "damping_tau_s": config["damping_tau_s"],
        "wsl": config["wsl"],
    }


def studies_sweep_settings():
    return {k: SWEEPS[k] for k in ("gmsp_fwhm_s", "ringdown_s", "solver")}


def angle_space_point(wildcards):
    """One batch of the Monte Carlo: its half-width, the study's seed, its chains [first, stop)
    (so a larger n_samples adds batches and leaves the full ones as they are), the nonlinear
    check's spacing, drive and batch solver."""
    point = ANGLE_SPACE.instance(wildcards)
    chains = batch_indices(_ANGLE["n_samples"], _ANGLE["batch_size"], int(point["batch"]))
    return {
        **point,
        "seed": _ANGLE["seed"],
        "first_sample": chains.start,
        "stop_sample": chains.stop,
        "nonlinear_every": _ANGLE["nonlinear_every"],
        "nonlinear_amplitude_m": SWEEPS["angle_tolerance"]["nonlinear_amplitude_m"],
        "solver": SWEEPS["angle_tolerance"]["solver"],
        "lanes": SWEEPS["angle_tolerance"]["lanes"],
    }


def batch_lanes():
    """The Monte Carlo's lock-step lane count (sweeps.angle_tolerance.lanes)."""
    return int(SWEEPS["angle_tolerance"]["lanes"])


def batch_kernel_tables(wildcards):
    """The kernel tables a Monte Carlo batch waits for: the explicit group's (with lanes = 1 every
    run is a single-chain run), and for lanes > 1 the batch group's, compiled for that count."""
    tables = ["results/benchmarks/kernels/explicit.csv"]
    return tables + (["results/benchmarks/kernels/batch.csv"] if batch_lanes() > 1 else [])


def amplitude_space_point(wildcards):
    return AMP_SPACE.instance(wildcards)


def sweep_settings_for_figure():
    return {
        "sweeps": SWEEPS,
        "calibration_half_width_deg": config["calibration"]["angle_half_width_deg"],
        "physics": studies_physics(),
    }
