"""Mutation check: does the fast test suite notice a wrong number?

Applies, one at a time and in a temporary copy of ``src/``, a curated list of physically
meaningful mutants (a misprint of the paper, a wrong convention, a sign, a swapped limit, a
reported error or coverage that is off), runs a focused subset of the fast tests against each
(``-m "not slow"``: the unit tests of the mutated module, its uncertainty tests and the headline
pins; the copy is put first on ``PYTHONPATH``) and reports which tests kill which mutant.

    python benchmarks/mutants.py                 # all mutants
    python benchmarks/mutants.py k_printed ...   # some of them, by name
    python benchmarks/mutants.py --list

How it counts:

* A **baseline run** comes first: every test subset the chosen mutants use runs on an unmutated
  copy of ``src/``. If any test fails, errors or times out there, no kill can be counted (a test
  failing anyway would "kill" every mutant): the script stops with exit status 2 and the list.
* A **kill** is a test that FAILS (an assertion, or an exception raised in the test body).
  A test that ERRORs (a fixture failed during setup) is reported in the ``errors`` column but not
  counted: it says that something broke, not which number is wrong. The shared fixtures are
  built so that the code under test fails tests rather than fixtures (``tests/conftest.py``:
  the config fixture stops on schema errors only, not on the semantic checks that use the
  library).
* A subset that runs past ``--timeout`` is reported as **timed out**: its partial output is not
  read, and the mutant is not counted as killed.
* A mutant is **killed** when at least two tests fail; one is "weak (1 test)".

Writes the kill table to stdout and ``results/benchmarks/mutants.csv``; the last line is
``k/n killed``; the exit status is 0 when every mutant is killed. A mutant of ``integrate/``
invalidates numba's cache of the copy (``compiled.drop_stale_cache``), so its kernels compile
again: minutes per mutant on a loaded machine.
"""
from __future__ import annotations

import argparse
import csv
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "src/granular_wsl"
#: every subset runs the fast tests only (pytest -m): a mutant is judged by what CI runs in minutes
FAST = ("-m", "not slow")

# Test subsets: each is one pytest invocation (paths, optionally "-k", expression).
PHYSICS = ("tests/unit/physics", "tests/unit/studies/test_design.py", "tests/unit/studies/test_headline_pins.py",
           "tests/unit/studies/test_calibration.py")
COMPILED = ("tests/unit/integrate/test_dop853.py", "-k",
            "excitation or hertz or series or rhs or conventions or nan_overlap or sine")
DRIVE = ("tests/unit/analysis/test_simulation_psd.py", "tests/unit/analysis/test_bloch.py", "-k",
         "envelope or chirp_sweeps or static or hertz_force or modal or period or drive")
DRIVE_COMPILED = ("tests/unit/integrate/test_dop853.py", "-k", "excitation or conventions")
RHS = ("tests/unit/integrate/test_dop853.py", "-k", "rhs or hertz or series or linear_model or gaussian_pulse_run")
ANALYSIS = ("tests/unit/analysis", "tests/unit/studies/test_headline_pins.py", "tests/unit/pipeline/test_config_trust.py")
SPECTRA = ("tests/unit/analysis/test_simulation_psd.py", "tests/unit/studies/test_experiment.py",
           "tests/unit/studies/test_headline_pins.py")
STUDIES = ("tests/unit/studies/test_design.py", "tests/unit/studies/test_headline_pins.py", "tests/unit/analysis/test_bloch.py")
EXPERIMENT = ("tests/unit/studies/test_experiment.py",)
BLOCH = ("tests/unit/analysis/test_bloch.py",)
# the uncertainties: their known-answer tests and the tests that use each reported error
UNC_ANALYSIS = ("tests/unit/analysis/test_uncertainty_analysis.py", "tests/unit/analysis/test_simulation_psd.py",
                "tests/unit/analysis/test_bloch.py", "tests/unit/studies/test_headline_pins.py")
UNC_STUDIES = ("tests/unit/studies/test_uncertainty_studies.py", "tests/unit/studies/test_tolerance.py",
               "tests/unit/studies/test_calibration.py", "tests/unit/studies/test_robust_design.py")
SOLVER_ERROR = ("tests/unit/analysis/test_uncertainty_analysis.py", "tests/unit/integrate/test_numerics.py", "-k",
                "solver or psd_uncertainty or peak_frequenc")
MC_STATS = ("tests/unit/analysis/test_mc_stats.py", "tests/unit/analysis/test_uncertainty_analysis.py",
            "tests/unit/studies/test_monte_carlo.py")
RINGDOWN = ("tests/unit/analysis/test_uncertainty_analysis.py", "tests/unit/studies/test_sweeps.py")


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str  # under src/granular_wsl/
    old: str
    new: str
    what: str
    tests: tuple[tuple[str, ...], ...]  # pytest invocations


M = Mutant
MUTANTS: list[Mutant] = [
    # --- parameters and contact law (physics/params, physics/contact) ---
    M("k_printed", "physics/contact.py", "return 1.5 * np.asarray(beta, dtype=float) ** (2.0 / 3.0)",
      "return 1.5 * np.asarray(beta, dtype=float) ** 0.5", "the paper's printed k = 3/2 beta^(1/2) F0^(1/3)", (PHYSICS,)),
    M("ellipk_modulus", "physics/contact.py", "float(scipy.special.ellipk(m))", "float(scipy.special.ellipk(math.sqrt(m)))",
      "K(e) for K(m): modulus for parameter", (PHYSICS,)),
    M("axis_ratio_flipped", "physics/contact.py", "return -math.expm1(-(4.0 / 3.0) * log_ratio)",
      "return -math.expm1((4.0 / 3.0) * log_ratio)", "approximate r2/r1 flipped to r1/r2 (beta unchanged)", (PHYSICS,)),
    M("prefactor_nu", "physics/params.py", "(3.0 * (1.0 - self.poisson_ratio**2))",
      "(3.0 * (1.0 - self.poisson_ratio))", "2E / (3 (1 - nu)) instead of (1 - nu^2)", (PHYSICS,)),
    M("mass_radius", "physics/params.py", "math.pi * self.radius**2 * self.height",
      "math.pi * self.radius * self.height", "m = rho pi R H", (PHYSICS,)),
    M("static_overlap_exponent", "physics/contact.py", "(precompression_N / np.asarray(beta, dtype=float)) ** (2.0 / 3.0)",
      "(precompression_N / np.asarray(beta, dtype=float)) ** (3.0 / 2.0)", "delta = (F0/beta)^(3/2)", (PHYSICS,)),
    # --- chain and band edges (physics/chain) ---
    M("boundary_overlap", "physics/chain.py", "return self.precompression_N / self.k_wall",
      "return 1.5 * self.precompression_N / self.k_wall", "wall overlap 1.5 F0/k_e (Hertz-like) for a linear spring",
      (PHYSICS, RHS)),
    M("band_edges_swapped", "physics/chain.py", '"f_b_hz": wb / (2 * np.pi),\n        "f_c_hz": wc / (2 * np.pi),',
      '"f_b_hz": wc / (2 * np.pi),\n        "f_c_hz": wb / (2 * np.pi),', "f_b and f_c swapped",
      (PHYSICS, BLOCH)),
    M("omega_c_factor", "physics/chain.py", "np.sqrt(2 * (ks + kh) / mass)", "np.sqrt((ks + kh) / mass)",
      "omega_c = sqrt((k_s + k_h)/m)", (PHYSICS, BLOCH)),
    # --- drive (physics/excitation, integrate/compiled) ---
    M("gmsp_sigma_width", "physics/excitation.py", "env = np.exp(-4 * math.log(2.0) * s**2 / self.fwhm_s**2)",
      "env = np.exp(-0.5 * s**2 / self.fwhm_s**2)", "FWHM read as sigma in the Python drive", (DRIVE, DRIVE_COMPILED)),
    M("chirp_rate_python", "physics/excitation.py", "(self.f_end_hz - self.f_start_hz) * t**2 / (2 * T)",
      "(self.f_end_hz - self.f_start_hz) * t**2 / T", "chirp sweeps to 55 kHz (rate doubled) in the Python drive",
      (DRIVE, DRIVE_COMPILED)),
    M("chirp_ends_compiled", "physics/excitation.py", "(self.amplitude_m, self.f_start_hz, self.f_end_hz, self.sweep_s",
      "(self.amplitude_m, self.f_end_hz, self.f_start_hz, self.sweep_s", "chirp ends swapped in the compiled drive", (COMPILED,)),
    M("gmsp_fwhm_compiled", "integrate/drive.py", "return -4 * math.log(2.0) * s**2 / fwhm**2",
      "return -2 * math.log(2.0) * s**2 / fwhm**2", "intensity FWHM in the compiled pulse", (COMPILED,)),
    # --- right-hand sides (physics/motion, integrate/compiled) ---
    M("damping_sign_python", "physics/motion.py", "return np.concatenate((v, force / m - damp * v))",
      "return np.concatenate((v, force / m + damp * v))", "anti-damping in the Python rhs",
      (RHS, ("tests/unit/physics",))),
    M("hertz_exponent", "physics/motion.py", "return np.expm1(1.5 * np.log1p(np.maximum(x, -1.0)))",
      "return np.expm1((5.0 / 3.0) * np.log1p(np.maximum(x, -1.0)))", "Hertz exponent 5/3 in the Python force",
      (("tests/unit/analysis/test_simulation_psd.py", "-k", "hertz or static or linear_model"), RHS)),
    M("damping_sign_compiled", "integrate/compiled.py", "dy[n + i] = f[i - 1] - f[i] - damp * y[n + i]",
      "dy[n + i] = f[i - 1] - f[i] + damp * y[n + i]", "anti-damping at the interior particles of the compiled rhs",
      (COMPILED,)),
    M("series_coefficient", "integrate/compiled.py", "    p = 0.375 + x * p", "    p = 0.385 + x * p",
      "C(3/2, 2) = 0.385 in the compiled series branch", (COMPILED,)),
    M("series_switch", "integrate/compiled.py", "n_far += abs(x) >= X_SERIES\n            f[j]",
      "n_far += abs(x) >= 10 * X_SERIES\n            f[j]", "series branch used up to |x| = 0.5 (single chain)",
      (COMPILED,)),
    # --- spectra, WSL picking, LDV (analysis, studies/experiment) ---
    M("psd_sampling", "analysis/spectra.py", "fs = 1.0 / dt", "fs = 1.01 / dt", "PSD sampling rate off by 1 %",
      (SPECTRA,)),
    M("wsl_pn_inverted", "analysis/wsl.py", "if pn > crit.max_participation or top in (1, p.size):",
      "if pn < crit.max_participation or top in (1, p.size):", "WSL localisation criterion inverted", (ANALYSIS,)),
    M("wsl_boundary_kept", "analysis/wsl.py", "if pn > crit.max_participation or top in (1, p.size):",
      "if pn > crit.max_participation:", "boundary-mode exclusion removed", (ANALYSIS,)),
    M("optical_band_edge", "analysis/wsl.py", 'return float(band_edges["f_b_hz"][cells].min()), float(band_edges["f_c_hz"][cells].max())',
      'return float(band_edges["f_b_hz"][cells].max()), float(band_edges["f_c_hz"][cells].max())',
      "optical band starts at the highest f_b", (ANALYSIS,)),
    M("ldv_angle", "studies/experiment.py", "c = math.cos(math.radians(rec.beam_angle_deg))",
      "c = math.cos(math.radians(rec.beam_angle_deg + 1.0))", "LDV reconstruction angle off by 1 deg", (EXPERIMENT,)),
    # --- Bloch (analysis/bloch) ---
    M("bo_period_centre_doubled", "analysis/bloch_stack.py", "    period = 1.0 / fp\n", "    period = 2.0 / fp\n",
      "T_B from the energy centre doubled", (STUDIES,)),
    M("bo_period_modes_doubled", "analysis/bloch.py", "return ModalBO(period_s=1.0 / df,", "return ModalBO(period_s=2.0 / df,",
      "T_B from the mode spacing doubled", (STUDIES,)),
    # --- design (studies/design) ---
    M("design_band_edge_inverse", "studies/design.py", "return mass * (2 * np.pi * f) ** 2 / 2.0",
      "return mass * (2 * np.pi * f) ** 2 / 4.0", "k_h = m omega_b^2 / 4 (Eq. 6 inverted wrongly)", (STUDIES,)),
    M("design_graded_parity", "studies/design.py", 'start = 1 if self.graded_contacts == "even" else 0',
      'start = 0 if self.graded_contacts == "even" else 1', "even/odd graded contacts swapped", (STUDIES,)),
    # --- reported errors and coverages: PSD peaks, BO period, solver share (analysis) ---
    M("psd_subbin_sign", "analysis/wsl.py", "shift = 0.5 * (a - c) / denom if denom != 0 else 0.0",
      "shift = -0.5 * (a - c) / denom if denom != 0 else 0.0",
      "parabolic sub-bin refinement of the PSD peaks with the wrong sign", (UNC_ANALYSIS,)),
    M("psd_full_bin_uncertainty", "analysis/wsl.py", "0.5 * psd.resolution_hz, psd.psd[:, i]",
      "psd.resolution_hz, psd.psd[:, i]", "PSD peak uncertainty one bin instead of half a bin", (UNC_ANALYSIS,)),
    M("bo_refine_sign", "analysis/bloch_stack.py", "shift = np.where(den < 0, 0.5 * (a - c) / den, 0.0)",
      "shift = np.where(den < 0, -0.5 * (a - c) / den, 0.0)",
      "parabolic refinement of the BO periodogram peak with the wrong sign", (UNC_ANALYSIS,)),
    M("bo_uncertainty_full_bin", "analysis/bloch_stack.py", "uncertainty_s=period**2 / (2.0 * record)",
      "uncertainty_s=period**2 / record", "BO period uncertainty the whole Rayleigh bin 1/T_w", (UNC_ANALYSIS,)),
    M("peak_error_subbin_sign", "analysis/errors.py", "shift = np.where(den != 0, 0.5 * (a - c)",
      "shift = np.where(den != 0, -0.5 * (a - c)",
      "sub-bin refinement of the work-precision peak shifts with the wrong sign", (SOLVER_ERROR,)),
    M("solver_error_loosest_row", "analysis/errors.py",
      'return float(min(cand, key=lambda r: float(r["rtol"]))["wsl_freq_error_hz"])',
      'return float(max(cand, key=lambda r: float(r["rtol"]))["wsl_freq_error_hz"])',
      "solver error read at the loosest listed rtol, not the nearest", (SOLVER_ERROR,)),
    M("psd_uncertainty_without_solver", "analysis/wsl_table.py",
      'table["freq_uncertainty_hz"] = table["resolution_uncertainty_hz"] + table["solver_error_hz"]',
      'table["freq_uncertainty_hz"] = table["resolution_uncertainty_hz"]',
      "PSD peak uncertainty without the solver's share", (SOLVER_ERROR,)),
    M("ringdown_refine_sign", "studies/sweeps.py", "shift = 0.5 * (a - c) / den if den != 0 else 0.0",
      "shift = -0.5 * (a - c) / den if den != 0 else 0.0", "ring-down peak refined with the wrong sign", (RINGDOWN,)),
    # --- Monte Carlo intervals (analysis/mc_stats, studies/tolerance, studies/robust_design) ---
    M("mean_ci_one_sided_quantile", "analysis/mc_stats.py", "half = scipy.stats.t.ppf(0.5 + level / 2, a.size - 1)",
      "half = scipy.stats.t.ppf(level, a.size - 1)", "95 % interval of the mean with the one-sided t quantile (90 %)",
      (MC_STATS,)),
    M("std_ci_without_kurtosis", "analysis/mc_stats.py", "var_ln = max(2.0 / (n - 1) + g2 / n, 0.0) / 4.0",
      "var_ln = max(2.0 / (n - 1), 0.0) / 4.0", "interval of sigma without the kurtosis correction", (MC_STATS,)),
    M("mc_sigma_se_half_n", "studies/tolerance.py", "math.sqrt(max(kappa - 1.0, 0.0) / (4 * x.size))",
      "math.sqrt(max(kappa - 1.0, 0.0) / (2 * x.size))", "standard error of the Monte Carlo sigma sqrt(2) too large",
      (MC_STATS,)),
    M("robust_fraction_se_variance", "studies/robust_design.py", 'out[key], out[key + "_se"] = p, math.sqrt(p * (1 - p) / n)',
      'out[key], out[key + "_se"] = p, p * (1 - p) / n', "binomial variance reported as the standard error",
      (UNC_STUDIES,)),
    M("robust_bootstrap_se_of_mean", "studies/robust_design.py", 'out[name + "_se"] = float(np.std(boot[:, k], ddof=1))',
      'out[name + "_se"] = float(np.std(boot[:, k], ddof=1) / np.sqrt(n_boot))',
      "paired-bootstrap error divided by sqrt(resamples)", (UNC_STUDIES,)),
    # --- tolerance budget coverage (studies/tolerance) ---
    M("budget_coverage_dropped", "studies/tolerance.py", "st = half / t.coverage", "st = half",
      "coverage factor of the tolerance budget dropped (tolerances double: ~68 % reported as 95 %)", (UNC_STUDIES,)),
    M("budget_uniform_variance", "studies/tolerance.py", "return float((g**2 * t**2).sum() / 3.0)",
      "return float((g**2 * t**2).sum())", "allocation with sigma = t for a uniform error in +-t (not t/sqrt 3)",
      (UNC_STUDIES,)),
    M("budget_miss_quantile", "studies/tolerance.py",
      'p = np.array([math.erf(k / math.sqrt(2.0)) for k in a["coverage"]])',
      'p = np.array([math.erf(k) for k in a["coverage"]])', "coverage promised erf(k), not erf(k / sqrt 2)",
      (UNC_STUDIES,)),
    # --- calibration's parameter errors (studies/calibration) ---
    M("calibration_no_inflation", "studies/calibration.py", "cov *= inflation", "cov *= 1.0",
      "covariance not inflated by chi^2/dof when the residuals exceed the sigmas", (UNC_STUDIES,)),
    M("calibration_log_std", "studies/calibration.py",
      "std = np.array([values[i] * sx[i] if n in LOG_PARAMETERS else sx[i]",
      "std = np.array([sx[i] if n in LOG_PARAMETERS else sx[i]", "std of a log-fitted parameter left in log units",
      (UNC_STUDIES,)),
    M("calibration_cov_singular_values", "studies/calibration.py", "cov = (vt.T / s**2) @ vt", "cov = (vt.T / s) @ vt",
      "covariance from 1/s instead of 1/s^2 of the Jacobian's singular values", (UNC_STUDIES,)),
]


def apply(mutant: Mutant, src_copy: Path) -> None:
    path = src_copy / mutant.file
    text = path.read_text()
    n = text.count(mutant.old)
    if n != 1:
        raise SystemExit(f"mutant {mutant.name}: the original text occurs {n} times in {mutant.file} (want 1); "
                         "update the mutant to the current source")
    path.write_text(text.replace(mutant.old, mutant.new))


@dataclass
class Outcome:
    failed: set[str]
    errors: set[str]
    timed_out: list[str]  # the subsets that ran past the time-out
    empty: list[str]  # the subsets that selected no test
    seconds: float


def _copy_src(tmp: Path) -> Path:
    dst = tmp / "src"
    shutil.copytree(ROOT / "src", dst, ignore=shutil.ignore_patterns("*.egg-info"))  # keeps numba caches (mtimes)
    return dst


def run_tests(src: Path, invocations: tuple[tuple[str, ...], ...], timeout_s: float) -> Outcome:
    """Run each pytest invocation (fast tests only) with ``src`` first on the path."""
    env = {**os.environ, "PYTHONPATH": f"{src}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           "PYTHONDONTWRITEBYTECODE": "1"}
    where = subprocess.run([sys.executable, "-c", "import granular_wsl; print(granular_wsl.__file__)"],
                           env=env, capture_output=True, text=True, check=True).stdout.strip()
    if not where.startswith(str(src)):
        raise SystemExit(f"the copy {src} is not the imported package ({where})")
    out = Outcome(set(), set(), [], [], 0.0)
    t0 = time.perf_counter()
    for args in invocations:
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfE", "--no-header", "-n", "0", *FAST, *args]
        try:
            res = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            out.timed_out.append(" ".join(args))
            continue
        if res.returncode == 5:  # pytest: no tests collected
            out.empty.append(" ".join(args))
        out.failed |= set(re.findall(r"^FAILED (\S+)", res.stdout, flags=re.M))
        out.errors |= set(re.findall(r"^ERROR (\S+)", res.stdout, flags=re.M))
        if res.returncode not in (0, 1, 5):  # interrupted, internal or usage error: nothing to count
            raise SystemExit(f"pytest {' '.join(args)} exited {res.returncode}:\n{res.stdout[-3000:]}{res.stderr[-3000:]}")
    out.seconds = time.perf_counter() - t0
    return out


def baseline(mutants: list[Mutant], timeout_s: float) -> tuple[Outcome, int]:
    """Every subset the mutants use, on the unmutated source; (outcome, number of subsets)."""
    subsets = tuple(dict.fromkeys(args for m in mutants for args in m.tests))
    with tempfile.TemporaryDirectory(prefix="mutant-baseline-") as tmp:
        return run_tests(_copy_src(Path(tmp)), subsets, timeout_s), len(subsets)


def run(mutant: Mutant, timeout_s: float) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        dst = _copy_src(Path(tmp))
        apply(mutant, dst / "granular_wsl")
        o = run_tests(dst, mutant.tests, timeout_s)
    n = len(o.failed)
    verdict = ("timed out" if o.timed_out else "SURVIVED" if n == 0 else "weak (1 test)" if n == 1 else "killed")
    return {"mutant": mutant.name, "file": mutant.file, "what": mutant.what, "verdict": verdict,
            "n_killing_tests": n, "errors": len(o.errors), "timed_out": " | ".join(o.timed_out),
            "seconds": round(o.seconds, 1), "killed_by": " ".join(sorted(o.failed)),
            "errored": " ".join(sorted(o.errors))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="mutants to run (default: all)")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per pytest invocation")
    ap.add_argument("--report", default=str(ROOT / "results" / "benchmarks" / "mutants.csv"))
    a = ap.parse_args(argv)
    if a.list:
        for m in MUTANTS:
            print(f"{m.name:32s} {m.file:26s} {m.what}")
        return 0
    unknown = set(a.names) - {m.name for m in MUTANTS}
    if unknown:
        raise SystemExit(f"unknown mutants {sorted(unknown)}; see --list")
    if len({m.name for m in MUTANTS}) != len(MUTANTS):
        raise SystemExit("two mutants share a name")
    chosen = [m for m in MUTANTS if not a.names or m.name in a.names]
    for m in chosen:  # every mutant applies to the current source before anything runs
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copytree(ROOT / PKG, Path(tmp) / "p")
            apply(m, Path(tmp) / "p")
    base, n_subsets = baseline(chosen, a.timeout)
    print(f"baseline: {n_subsets} test subsets on the unmutated source, {base.seconds:.1f} s: "
          f"{len(base.failed)} failed, {len(base.errors)} errors, {len(base.timed_out)} timed out, "
          f"{len(base.empty)} selecting no test", flush=True)
    if base.failed or base.errors or base.timed_out or base.empty:
        for what, items in (("failed", base.failed), ("error", base.errors), ("timed out", base.timed_out),
                            ("no test selected", base.empty)):
            for item in sorted(items):
                print(f"  {what}: {item}")
        print("the clean source does not pass these subsets: no kill can be counted. Fix the tests or the "
              "source first (or raise --timeout).")
        return 2
    rows = []
    for m in chosen:
        r = run(m, a.timeout)
        rows.append(r)
        extra = f", {r['errors']} errors (not counted)" if r["errors"] else ""
        extra += f"  (timed out: {r['timed_out']})" if r["timed_out"] else ""
        print(f"{m.name:32s} {r['verdict']:14s} {r['n_killing_tests']:3d} tests {r['seconds']:7.1f} s{extra}", flush=True)
    Path(a.report).parent.mkdir(parents=True, exist_ok=True)
    with open(a.report, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    by = {v: [r["mutant"] for r in rows if r["verdict"] == v] for v in ("killed", "weak (1 test)", "SURVIVED", "timed out")}
    print(f"weak (1 test): {by['weak (1 test)'] or 'none'}; survivors: {by['SURVIVED'] or 'none'}; "
          f"timed out: {by['timed out'] or 'none'}; report {a.report}")
    print(f"{len(by['killed'])}/{len(rows)} killed")
    return 0 if len(by["killed"]) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
