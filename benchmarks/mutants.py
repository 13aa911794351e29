"""Mutation check: does the fast test suite notice a wrong number?

Applies, one at a time and in a temporary copy of ``src/``, a curated list of physically
meaningful mutants (a misprint of the paper, a wrong convention, a sign, a swapped limit), runs
a focused fast subset of the tests against each (the unit tests of the mutated layer and the
headline pins; the copy is put first on ``PYTHONPATH``) and reports which tests kill which
mutant. Goal: every mutant killed, each by at least two tests.

    python benchmarks/mutants.py                 # all mutants
    python benchmarks/mutants.py k_printed ...   # some of them, by name
    python benchmarks/mutants.py --list

Writes the kill table to stdout and ``results/benchmarks/mutants.csv``. A mutant of
``integrate/`` invalidates numba's cache of the copy (``compiled.drop_stale_cache``), so its
kernels compile again: minutes per mutant on a loaded machine.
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

# Test subsets: each is one pytest invocation (paths, optionally "-k", expression).
PHYSICS = ("tests/unit/physics", "tests/unit/studies/test_design.py", "tests/unit/studies/test_headline_pins.py",
           "tests/unit/studies/test_calibration.py")
COMPILED = ("tests/unit/integrate/test_dop853.py", "-k",
            "excitation or hertz or series or rhs or conventions or nan_overlap or sine")
DRIVE = ("tests/unit/analysis/test_simulation_psd.py", "tests/unit/analysis/test_bloch.py", "-k",
         "envelope or chirp_sweeps or static or hertz_force or modal or period or drive")
DRIVE_COMPILED = ("tests/unit/integrate/test_dop853.py", "-k", "excitation or conventions")
RHS = ("tests/unit/integrate/test_dop853.py", "-k", "rhs or hertz or series or linear_model or gaussian_pulse_run")
ANALYSIS = ("tests/unit/analysis", "tests/unit/studies/test_headline_pins.py", "-k",
            "not psd_peaks_equal and not psd_peaks_match and not resolution_is_one and not recovers_the_nominal")
SPECTRA = ("tests/unit/analysis/test_simulation_psd.py", "tests/unit/studies/test_experiment.py",
           "tests/unit/studies/test_headline_pins.py")
STUDIES = ("tests/unit/studies/test_design.py", "tests/unit/studies/test_headline_pins.py", "tests/unit/analysis/test_bloch.py")
EXPERIMENT = ("tests/unit/studies/test_experiment.py",)
BLOCH = ("tests/unit/analysis/test_bloch.py",)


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
    M("gmsp_sigma_width", "physics/excitation.py", "env = np.exp(-4 * math.log(2.0) * s**2 / exc.fwhm_s**2)",
      "env = np.exp(-0.5 * s**2 / exc.fwhm_s**2)", "FWHM read as sigma in the Python drive", (DRIVE, DRIVE_COMPILED)),
    M("chirp_rate_python", "physics/excitation.py", "(exc.f_end_hz - exc.f_start_hz) * t**2 / (2 * T)",
      "(exc.f_end_hz - exc.f_start_hz) * t**2 / T", "chirp sweeps to 55 kHz (rate doubled) in the Python drive",
      (DRIVE, DRIVE_COMPILED)),
    M("chirp_ends_compiled", "integrate/compiled.py", "        f1 = ex[2]\n        f2 = ex[3]",
      "        f1 = ex[3]\n        f2 = ex[2]", "chirp ends swapped in the compiled drive", (COMPILED,)),
    M("gmsp_fwhm_compiled", "integrate/compiled.py", "env = np.exp(-4 * math.log(2.0) * s**2 / fwhm**2)",
      "env = np.exp(-2 * math.log(2.0) * s**2 / fwhm**2)", "intensity FWHM in the compiled pulse", (COMPILED,)),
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
    M("bo_period_centre_doubled", "analysis/bloch.py", "    period = 1.0 / fp\n", "    period = 2.0 / fp\n",
      "T_B from the energy centre doubled", (STUDIES,)),
    M("bo_period_modes_doubled", "analysis/bloch.py", "return ModalBO(period_s=1.0 / df,", "return ModalBO(period_s=2.0 / df,",
      "T_B from the mode spacing doubled", (STUDIES,)),
    # --- design (studies/design) ---
    M("design_band_edge_inverse", "studies/design.py", "return mass * (2 * np.pi * f) ** 2 / 2.0",
      "return mass * (2 * np.pi * f) ** 2 / 4.0", "k_h = m omega_b^2 / 4 (Eq. 6 inverted wrongly)", (STUDIES,)),
    M("design_graded_parity", "studies/design.py", 'start = 1 if self.graded_contacts == "even" else 0',
      'start = 0 if self.graded_contacts == "even" else 1', "even/odd graded contacts swapped", (STUDIES,)),
]


def apply(mutant: Mutant, src_copy: Path) -> None:
    path = src_copy / mutant.file
    text = path.read_text()
    n = text.count(mutant.old)
    if n != 1:
        raise SystemExit(f"mutant {mutant.name}: the original text occurs {n} times in {mutant.file} (want 1); "
                         "update the mutant to the current source")
    path.write_text(text.replace(mutant.old, mutant.new))


def run(mutant: Mutant, timeout_s: float) -> dict:
    with tempfile.TemporaryDirectory(prefix=f"mutant-{mutant.name}-") as tmp:
        dst = Path(tmp) / "src"
        shutil.copytree(ROOT / "src", dst, ignore=shutil.ignore_patterns("*.egg-info"))  # keeps numba caches (mtimes)
        apply(mutant, dst / "granular_wsl")
        env = {**os.environ, "PYTHONPATH": f"{dst}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
               "PYTHONDONTWRITEBYTECODE": "1"}
        where = subprocess.run([sys.executable, "-c", "import granular_wsl; print(granular_wsl.__file__)"],
                               env=env, capture_output=True, text=True, check=True).stdout.strip()
        if not where.startswith(str(dst)):
            raise SystemExit(f"the mutant copy is not the imported package ({where})")
        killed, errors, t0, timed_out = [], [], time.perf_counter(), False
        for args in mutant.tests:
            cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfE", "--no-header", *args]
            try:
                out = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                                     timeout=timeout_s).stdout
            except subprocess.TimeoutExpired as e:
                out = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
                timed_out = True
            killed += re.findall(r"^FAILED (\S+)", out, flags=re.M)
            errors += re.findall(r"^ERROR (\S+)", out, flags=re.M)
        return {"mutant": mutant.name, "file": mutant.file, "what": mutant.what,
                "n_killing_tests": len(set(killed)), "errors": len(set(errors)), "timed_out": timed_out,
                "seconds": round(time.perf_counter() - t0, 1), "killed_by": " ".join(sorted(set(killed)))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="mutants to run (default: all)")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per pytest invocation")
    ap.add_argument("--report", default=str(ROOT / "results" / "benchmarks" / "mutants.csv"))
    a = ap.parse_args(argv)
    if a.list:
        for m in MUTANTS:
            print(f"{m.name:28s} {m.file:24s} {m.what}")
        return 0
    chosen = [m for m in MUTANTS if not a.names or m.name in a.names]
    unknown = set(a.names) - {m.name for m in MUTANTS}
    if unknown:
        raise SystemExit(f"unknown mutants {sorted(unknown)}; see --list")
    for m in chosen:  # every mutant applies to the current source before anything runs
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copytree(ROOT / PKG, Path(tmp) / "p")
            apply(m, Path(tmp) / "p")
    rows = []
    for m in chosen:
        r = run(m, a.timeout)
        rows.append(r)
        verdict = "SURVIVED" if r["n_killing_tests"] == 0 else ("weak (1 test)" if r["n_killing_tests"] == 1 else "killed")
        print(f"{m.name:28s} {verdict:14s} {r['n_killing_tests']:3d} tests {r['seconds']:7.1f} s"
              f"{'  (timed out)' if r['timed_out'] else ''}", flush=True)
    Path(a.report).parent.mkdir(parents=True, exist_ok=True)
    with open(a.report, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    survivors = [r["mutant"] for r in rows if r["n_killing_tests"] == 0]
    weak = [r["mutant"] for r in rows if r["n_killing_tests"] == 1]
    print(f"{len(rows)} mutants: {len(rows) - len(survivors)} killed, {len(weak)} by one test only, "
          f"survivors: {survivors or 'none'}; report {a.report}")
    return 1 if survivors else 0


if __name__ == "__main__":
    sys.exit(main())
