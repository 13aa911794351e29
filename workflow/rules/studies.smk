# Studies beyond the paper: angle-tolerance and drive-amplitude sweeps (Snakemake parameter
# spaces), calibration of physical parameters to the WSLs, and the claim audit.
import pandas as pd
from snakemake.utils import Paramspace

SWEEPS = config["sweeps"]
_GRID = "full" if SWEEPS["full_size"] else "default"


def _studies_check():
    """Semantic checks of the sweeps/claims sections, before any job runs."""
    problems = []
    ch = SWEEPS["chain"]
    if ch not in config["chains"]:
        problems.append(f"sweeps.chain: got {ch!r}; not a configured chain. Fix: use one of {sorted(config['chains'])}.")
    else:
        amin = min(config["chains"][ch]["angles_deg"])
        for hw in SWEEPS["angle_tolerance"][_GRID]["half_widths_deg"]:
            if hw >= amin:
                problems.append(f"sweeps.angle_tolerance.{_GRID}.half_widths_deg: got {hw!r}; must be below the "
                                f"smallest contact angle of chain {ch!r} ({amin} deg), else it crosses 0 (line contact). "
                                "Fix: lower it.")
    sc = config["claims"]["scene"]
    if sc not in config["scenes"]:
        problems.append(f"claims.scene: got {sc!r}; not a configured scene. Fix: use one of {sorted(config['scenes'])}.")
    hw = config["calibration"]["angle_half_width_deg"]
    if hw not in SWEEPS["angle_tolerance"][_GRID]["half_widths_deg"]:
        problems.append(f"calibration.angle_half_width_deg: got {hw!r}; not in sweeps.angle_tolerance.{_GRID}."
                        "half_widths_deg. Fix: add it there or pick one of them.")
    if problems:
        sys.exit("granular-wsl: config error(s):\n  - " + "\n  - ".join(problems))


_studies_check()

_ANGLE = SWEEPS["angle_tolerance"][_GRID]
ANGLE_SPACE = Paramspace(
    pd.DataFrame([{"half_width_deg": float(h), "seed": int(s)} for h in _ANGLE["half_widths_deg"] for s in _ANGLE["seeds"]]),
    filename_params="*",
)
_AMP = SWEEPS["amplitude"][_GRID]
AMP_SPACE = Paramspace(
    pd.DataFrame([{"wsl": str(w), "drive": float(d)} for w in _AMP["wsl"] for d in _AMP["drives"]]),
    filename_params="*",
)


def studies_physics():
    """Everything needed to rebuild the sweeps' chain from its angles (Eq. 2)."""
    return {
        "chain": SWEEPS["chain"],
        "angles_deg": list(config["chains"][SWEEPS["chain"]]["angles_deg"]),
        "material": config["material"],
        "precompression_N": config["precompression_N"],
        "boundary": config["boundary"],
        "eccentricity": config["contact_law"]["eccentricity"],
        "damping_tau_s": config["damping_tau_s"],
        "wsl": config["wsl"],
    }


def studies_sweep_settings():
    return {k: SWEEPS[k] for k in ("gmsp_fwhm_s", "ringdown_s", "solver")}


def angle_point(wildcards):
    return {**ANGLE_SPACE.instance(wildcards), **{k: _ANGLE[k] for k in ("samples_per_seed", "nonlinear_per_seed")},
            "nonlinear_amplitude_m": SWEEPS["angle_tolerance"]["nonlinear_amplitude_m"]}


def amplitude_point(wildcards):
    return AMP_SPACE.instance(wildcards)


rule sweep_angle_tolerance:
    output:
        table=f"results/sweeps/angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.csv",
    params:
        physics=studies_physics(),
        sweep=studies_sweep_settings(),
        point=angle_point,
    log:
        f"logs/sweep_angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/rules/sweep_angle_tolerance/{ANGLE_SPACE.wildcard_pattern}.tsv"
    resources:
        runtime=10 if not SWEEPS["full_size"] else 60,
        mem_mb=1000,
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/sweep_angle_tolerance.py"


rule sweep_amplitude:
    output:
        table=f"results/sweeps/amplitude/{AMP_SPACE.wildcard_pattern}.csv",
    params:
        physics=studies_physics(),
        sweep=studies_sweep_settings(),
        point=amplitude_point,
    log:
        f"logs/sweep_amplitude/{AMP_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/rules/sweep_amplitude/{AMP_SPACE.wildcard_pattern}.tsv"
    resources:
        runtime=10,
        mem_mb=1000,
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/sweep_amplitude.py"


def sweep_settings_for_figure():
    return {"sweeps": SWEEPS, "calibration_half_width_deg": config["calibration"]["angle_half_width_deg"]}


rule angle_tolerance_table:
    input:
        parts=expand("results/sweeps/angle_tolerance/{params}.csv", params=ANGLE_SPACE.instance_patterns),
    output:
        table="results/tables/angle_tolerance.csv",
        summary="results/tables/angle_tolerance_summary.csv",
        png="results/figures/sweep_angle_tolerance.png",
        pdf="results/figures/sweep_angle_tolerance.pdf",
    params:
        study="angle_tolerance",
        half_width_deg=config["calibration"]["angle_half_width_deg"],
        settings=sweep_settings_for_figure(),
    log:
        "logs/angle_tolerance_table/angle_tolerance_table.log",
    benchmark:
        "results/benchmarks/rules/angle_tolerance_table/angle_tolerance_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/sweep_table.py"


rule amplitude_sweep_table:
    input:
        parts=expand("results/sweeps/amplitude/{params}.csv", params=AMP_SPACE.instance_patterns),
    output:
        table="results/tables/amplitude_sweep.csv",
        summary="results/tables/amplitude_sweep_summary.csv",
        png="results/figures/sweep_amplitude.png",
        pdf="results/figures/sweep_amplitude.pdf",
    params:
        study="amplitude",
        half_width_deg=config["calibration"]["angle_half_width_deg"],
        settings=sweep_settings_for_figure(),
    log:
        "logs/amplitude_sweep_table/amplitude_sweep_table.log",
    benchmark:
        "results/benchmarks/rules/amplitude_sweep_table/amplitude_sweep_table.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/sweep_table.py"


rule calibration:
    input:
        angle_summary="results/tables/angle_tolerance_summary.csv",
        paper="data_ref/wsl_frequencies.csv",
    output:
        table="results/tables/calibration.csv",
        residuals="results/tables/calibration_residuals.csv",
        sensitivity="results/tables/calibration_sensitivity.csv",
        png="results/figures/calibration.png",
        pdf="results/figures/calibration.pdf",
    params:
        physics=studies_physics(),
        calibration=config["calibration"],
    log:
        "logs/calibration/calibration.log",
    benchmark:
        "results/benchmarks/rules/calibration/calibration.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/calibration.py"


rule claims:
    input:
        claims="data_ref/claims.csv",
        parameters="data_ref/model_parameters.csv",
        paper_wsl="data_ref/wsl_frequencies.csv",
        sim=f"results/sims/{config['claims']['scene']}.h5",
        calibration="results/tables/calibration.csv",
        amplitude="results/tables/amplitude_sweep_summary.csv",
    output:
        table="results/tables/claims.csv",
    params:
        physics=studies_physics(),
        claims=config["claims"],
        damping_tau_s=config["damping_tau_s"],
    log:
        "logs/claims/claims.log",
    benchmark:
        "results/benchmarks/rules/claims/claims.tsv"
    conda:
        "../envs/granular-wsl.yaml"
    script:
        "../scripts/claims.py"


ALL_TARGETS.extend(
    [
        "results/tables/angle_tolerance.csv",
        "results/tables/amplitude_sweep.csv",
        "results/figures/sweep_angle_tolerance.png",
        "results/figures/sweep_amplitude.png",
        "results/tables/calibration.csv",
        "results/tables/claims.csv",
    ]
)
