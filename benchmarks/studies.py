"""Each study's own work, this tree against a base commit, side by side in one run.

    python benchmarks/studies.py [--results DIR] [--base 265c707] [--rounds 3] [--only a,b]

A study is the package call its workflow script makes (design_search: design_search_table;
tolerance_budget: sensitivity_table + tolerance_study; robust_design: robust_design_study per
family; sweep_amplitude: opening_scale + amplitude_point; noise_sweep; calibration_study;
bloch_table: bloch_table_row per scene), on the inputs of a finished pipeline run in DIR
(default: this tree's results/; both trees read the same files), with each tree's own
config.yaml (the base's sweeps integrate with SciPy DOP853, this tree's with dop853-numba).

The base commit is exported with ``git archive`` into a temporary folder. Every case (one job of
the pipeline: a design, a scene, an amplitude point) runs in a fresh interpreter with
PYTHONPATH set to the tree's src/ and one BLAS thread, as Snakemake runs a job of one thread;
the interpreter times the call alone (process CPU and wall), not its imports. Rounds interleave
the trees (base first in odd rounds, ours first in even ones). Printed per study: CPU seconds
summed over its cases, median [min-max] over the rounds, and the median of the per-round ratios;
then the tables both trees wrote in the last round compared (bytes, else the largest relative
difference per column), the load average and a fixed workload (``harness.host_line``) before
and after (benchmarks/harness.py). One warm-up round per tree, untimed, fills numba's cache.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASES: dict[str, list[str]] = {
    "design_search": ["linear", "quadratic", "quadratic_soft90"],
    "tolerance_budget": ["pulse_wsl1", "bo_linear"],
    "robust_design": ["all"],
    "sweep_amplitude": ["0.0043", "0.3", "0.6", "0.9", "1.2"],
    "noise_sweep": ["chirp"],
    "calibration": ["all"],
    "bloch_table": ["all"],
}


# ------------------------------------------------------------------------------ one case (worker)

def _resolve_design():
    """``resolve_design`` of the tree under test: pipeline.design_config, or studies.design_fit in a
    base tree from before it moved."""
    try:
        from granular_wsl.pipeline.design_config import resolve_design
    except ImportError:
        from granular_wsl.studies.design_fit import resolve_design
    return resolve_design


def _fit_source():
    try:
        from granular_wsl.pipeline.design_config import fit_source
    except ImportError:
        from granular_wsl.studies.design_fit import fit_source
    return fit_source

def _worker(study: str, case: str, tree: Path, results: Path, out: Path) -> dict[str, float]:
    """Run one case with the package of ``tree`` (already on sys.path); its tables go to ``out``."""
    import pandas as pd

    from granular_wsl.pipeline.config import check_files
    from granular_wsl.pipeline.io import read_csv, write_csv

    cfg = check_files([], tree / "config.yaml")
    claims = read_csv(tree / "data_ref" / "fig5_claims.csv").set_index("design")
    call = _PREPARE[study](cfg, case, tree, results, claims)
    from harness import timed  # this script's folder, benchmarks/, is sys.path[0] of the worker

    tables, t = timed(call)
    cpu, wall = t.cpu_s, t.wall_s
    out.mkdir(parents=True, exist_ok=True)
    for name, table in tables.items():
        write_csv(out / f"{study}_{case}_{name}.csv", table if isinstance(table, pd.DataFrame) else pd.DataFrame(table))
    return {"cpu_s": cpu, "wall_s": wall}


def _design_search(cfg, case, tree, results, claims):
    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.studies.design import design_search_table
    resolve_design = _resolve_design()

    d = {k: v for k, v in resolve_design(cfg["designs"], case).items() if k != "description"}
    args = (case, d, Material.from_config(cfg["material"]), float(cfg["precompression_N"]),
            Boundary.from_config(cfg["boundary"]), float(cfg["damping_tau_s"]), cfg["contact_law"]["eccentricity"],
            claims.loc[d["paper_claim"]])
    return lambda: {"table": design_search_table(*args)}


def _tolerance_budget(cfg, case, tree, results, claims):
    from granular_wsl.analysis.sensitivity import sensitivity_table, wsl_modes
    from granular_wsl.analysis.wsl import WSLCriteria
    from granular_wsl.physics.linear import eigenmodes
    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.pipeline.io import read_csv
    from granular_wsl.pipeline.resolve import resolve_scene
    from granular_wsl.pipeline.scene import chain_for_scene, excitation_shape
    from granular_wsl.studies.tolerance import Target, tolerance_study

    sc, s = resolve_scene(cfg, case), cfg["sensitivity"]
    st, mc, bd = s["budgets"][case], s["monte_carlo"], s["budget"]
    chain = chain_for_scene(sc, read_csv(results / "chains" / f"{sc['chain']}.csv"))
    mat, crit, ecc = Material.from_config(sc["material"]), WSLCriteria(**sc["wsl"]), cfg["contact_law"]["eccentricity"]

    def run():
        modes = eigenmodes(chain)
        exc = excitation_shape(sc, {w: modes.freq_hz[i] for w, i in wsl_modes(chain, modes, crit).items()})
        table = sensitivity_table(chain, mat, ecc, crit, exc)
        targets = [Target.from_config(q, t, bd["coverage"]) for q, t in st["targets"].items()]
        try:  # this tree: a settings object and a chain factory
            from granular_wsl.pipeline.settings import scene_chain_factory, tolerance_settings
        except ImportError:  # a base tree of the flat signature
            r = tolerance_study(table, chain.angles_deg, targets, st["monte_carlo_quantities"], mc["sigmas_deg"],
                                mc["samples"], mc["seed"], mc["agree_rel"], bd["max_tolerance_deg"], bd["allocation"],
                                bd["check_samples"], bd["seed"], mat, chain.precompression_N,
                                Boundary.from_config(sc["boundary"]), ecc, crit, exc)
        else:
            r = tolerance_study(table, chain.angles_deg, targets, st["monte_carlo_quantities"],
                                tolerance_settings(mc, bd), scene_chain_factory(sc, chain.precompression_N, ecc),
                                crit, exc)
        return {"budget": r.budget, "mc": r.comparison, "check": r.check}
    return run


def _robust_design(cfg, case, tree, results, claims):
    import pandas as pd

    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.pipeline.io import read_csv
    from granular_wsl.studies.design import DesignSpec
    from granular_wsl.studies.design_fit import apply_fit
    resolve_design = _resolve_design()
    from granular_wsl.studies.robust_design import ChainSetup, Claim, robust_design_study

    st = cfg["sensitivity"]["robust_design"]
    mat, bnd = Material.from_config(cfg["material"]), Boundary.from_config(cfg["boundary"])
    jobs = []
    for fam in st["families"]:
        d = {k: v for k, v in resolve_design(cfg["designs"], fam).items() if k != "description"}
        d = apply_fit(d, read_csv(results / "tables" / f"design_fit_{fam}.csv"), fam)
        base = DesignSpec.from_config(fam, {k: v for k, v in d.items() if k != "angle_resolution_deg"})
        setup = ChainSetup.from_search(d["search"], mat, float(cfg["precompression_N"]), bnd, cfg["damping_tau_s"],
                                       cfg["contact_law"]["eccentricity"])
        jobs.append((fam, read_csv(results / "tables" / f"design_search_{fam}.csv"), base, setup,
                     Claim.from_row(claims.loc[d["paper_claim"]], st["period_weight"])))

    def run():
        try:  # this tree: a settings object
            from granular_wsl.studies.robust_design import RobustDesignSettings
        except ImportError:  # a base tree of the flat signature
            parts = [robust_design_study(fam, search, base, setup, claim, st["resolutions_deg"], st["samples"],
                                         st["seed"], st["screen_top_k"], st["screen_samples"], st["screen_seed"],
                                         st["bootstrap"], st.get("refine")) for fam, search, base, setup, claim in jobs]
        else:
            parts = [robust_design_study(fam, search, base, setup, claim, RobustDesignSettings.from_config(st))
                     for fam, search, base, setup, claim in jobs]
        return {"table": pd.concat([p.summary for p in parts], ignore_index=True),
                "objective": pd.concat([p.objective for p in parts], ignore_index=True)}
    return run


def _sweep_amplitude(cfg, case, tree, results, claims):
    from granular_wsl.analysis.wsl import WSLCriteria
    from granular_wsl.integrate import Solver
    from granular_wsl.physics.chain import build_chain
    from granular_wsl.physics.motion import Model
    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.analysis.wsl_tracking import wsl_reference
    from granular_wsl.studies.sweeps import amplitude_point, opening_scale

    sw = cfg["sweeps"]
    chain = build_chain(sw["chain"], cfg["chains"][sw["chain"]]["angles_deg"], Material.from_config(cfg["material"]),
                        float(cfg["precompression_N"]), Boundary.from_config(cfg["boundary"]),
                        cfg["contact_law"]["eccentricity"])
    ref = wsl_reference(chain, WSLCriteria(**cfg["wsl"]))
    model, solver = Model("hertz", float(cfg["damping_tau_s"])), Solver.from_config(sw["solver"])
    fwhm, ring = float(sw["gmsp_fwhm_s"]), float(sw["ringdown_s"])

    def run():
        scale = opening_scale(chain, ref, "WSL1", model, solver, fwhm, ring)
        row = amplitude_point(chain, ref, "WSL1", float(case) * scale, model, solver, fwhm, ring)
        return {"point": {k: [v] for k, v in {"drive": float(case), "opening_scale_m": scale, **row}.items()
                          if k != "integrator"}}
    return run


def _noise_sweep(cfg, case, tree, results, claims):
    from granular_wsl.analysis.wsl import WSLCriteria
    from granular_wsl.physics.chain import local_band_edges
    from granular_wsl.pipeline.io import read_csv, read_simulation
    from granular_wsl.pipeline.resolve import resolve_scene
    from granular_wsl.pipeline.scene import chain_for_scene
    from granular_wsl.studies import experiment as ex

    sw = cfg["experiment"]["noise_sweep"]
    sc = resolve_scene(cfg, sw["scene"])
    ldv = {k: v for k, v in cfg["experiment"].items() if k not in ("recordings", "noise_sweep", "match_rel_distance")}
    sim, _ = read_simulation(results / "sims" / f"{sw['scene']}.h5")
    chain = chain_for_scene(sc, read_csv(results / "chains" / f"{sc['chain']}.csv"))
    p = sc["psd"]
    peaks = ex.peaks_from_table(read_csv(results / "wsl" / f"psd_{sw['scene']}.csv"))
    psd = {"window": p["window"], "nperseg": p["nperseg"], "t_start_s": float(p["t_start_s"]), "f_max_hz": float(p["f_max_hz"])}

    def run():
        try:  # this tree: a settings object
            from granular_wsl.studies.experiment import NoiseSweepSettings
        except ImportError:  # a base tree of the flat signature
            sweep = ex.noise_sweep(sim.t, sim.v, ex.settings_from_config(ldv), sw["snr_db"], int(sw["seeds"]), peaks,
                                   local_band_edges(chain), WSLCriteria(**sc["wsl"]), psd, float(sw["freq_tol_bins"]))
        else:
            sweep = ex.noise_sweep(sim.t, sim.v, ex.settings_from_config(ldv), NoiseSweepSettings.from_config(sw), peaks,
                                   local_band_edges(chain), WSLCriteria(**sc["wsl"]), psd)
        return {"table": sweep, "summary": ex.sweep_summary(sweep)}
    return run


def _calibration(cfg, case, tree, results, claims):
    from granular_wsl.physics.params import Boundary, Material
    from granular_wsl.pipeline.io import read_csv
    from granular_wsl.studies import calibration as cal
    from granular_wsl.studies.sweeps import wsl_covariance

    c = cfg["calibration"]
    model = cal.ChainModel(tuple(cfg["chains"][cfg["sweeps"]["chain"]]["angles_deg"]), Material.from_config(cfg["material"]),
                           float(cfg["precompression_N"]), Boundary.from_config(cfg["boundary"]),
                           cfg["contact_law"]["eccentricity"])
    paper = read_csv(tree / "data_ref" / "wsl_frequencies.csv")
    measured = paper[paper["source"] == "experimental"].set_index("label")["freq_hz"].to_dict()
    angle_table = read_csv(results / "tables" / "angle_tolerance.csv")

    def run():
        labels = list(cal.reference_for(model).labels)
        cov = wsl_covariance(angle_table, float(c["angle_half_width_deg"]), labels)
        st = cal.calibration_study(model, measured, cov, c)
        return {"table": st.rows, "residuals": st.residuals, "sensitivity": st.sensitivity_rows}
    return run


def _bloch_table(cfg, case, tree, results, claims):
    import pandas as pd

    from granular_wsl.physics.excitation import with_amplitude
    from granular_wsl.pipeline.io import read_csv, read_simulation
    from granular_wsl.pipeline.resolve import resolve_scene
    from granular_wsl.pipeline.scene import chain_for_scene, excitation_shape
    from granular_wsl.studies.design import bloch_table_row
    from granular_wsl.studies.design_fit import apply_fit, fit_columns
    resolve_design, fit_source = _resolve_design(), _fit_source()

    jobs = []
    for name in sorted(cfg["scenes"]):
        sc = resolve_scene(cfg, name)
        if "bloch" not in sc["products"]:
            continue
        sc = {**sc, "bloch": cfg["scenes"][name]["bloch"]}
        sim, attrs = read_simulation(results / "sims" / f"{name}.h5")
        table = read_csv(results / "chains" / f"{sc['chain']}.csv")
        design = {}
        if sc["chain"] in cfg["designs"]:
            design = {k: v for k, v in resolve_design(cfg["designs"], sc["chain"]).items() if k != "description"}
            src = fit_source(cfg["designs"], sc["chain"])
            design = apply_fit(design, read_csv(results / "tables" / f"design_fit_{src}.csv"), sc["chain"]) if src else design
        jobs.append((name, sc, sim, attrs, table, design))

    def run():
        rows = []
        for name, sc, sim, attrs, table, design in jobs:
            claim = claims.loc[design["paper_claim"]] if design.get("paper_claim") in claims.index else None
            exc = with_amplitude(excitation_shape(sc), float(attrs["amplitude_m"]))
            try:  # this tree: the simulation and a settings object
                from granular_wsl.studies.design import BlochSettings
            except ImportError:  # a base tree of the flat signature
                row = bloch_table_row(name, chain_for_scene(sc, table), table, exc, sim.t, sim.u, sim.v, sim.u0,
                                      sc["bloch"], design, claim, attrs)
            else:
                row = bloch_table_row(name, chain_for_scene(sc, table), exc, sim, BlochSettings.from_config(sc["bloch"]), design,
                                      claim, attrs)
            row.update(fit_columns(design, nonlinear=attrs.get("model_contact", "") != "linear"))
            rows.append(row)
        return {"table": pd.DataFrame(rows)}
    return run


_PREPARE = {"design_search": _design_search, "tolerance_budget": _tolerance_budget, "robust_design": _robust_design,
            "sweep_amplitude": _sweep_amplitude, "noise_sweep": _noise_sweep, "calibration": _calibration,
            "bloch_table": _bloch_table}


# ------------------------------------------------------------------------------ the comparison
def _run_case(tree: Path, study: str, case: str, results: Path, out: Path) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", study, case, "--tree", str(tree),
           "--results", str(results), "--out", str(out)]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"{study} {case} with {tree} failed:\n{r.stderr[-3000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _compare_tables(a: Path, b: Path) -> list[str]:
    """One line per table: byte-identical, or the columns that differ with their largest relative difference."""
    import numpy as np
    import pandas as pd

    lines = []
    for fa in sorted(a.glob("*.csv")):
        fb = b / fa.name
        if fa.read_bytes() == fb.read_bytes():
            lines.append(f"  {fa.stem}: byte-identical")
            continue
        x, y = pd.read_csv(fa), pd.read_csv(fb)
        if x.shape != y.shape or list(x.columns) != list(y.columns):
            lines.append(f"  {fa.stem}: shape or columns differ ({x.shape} vs {y.shape})")
            continue
        diffs = []
        for c in x.columns:
            if x[c].dtype.kind in "fi" and y[c].dtype.kind in "fi":
                u, v = x[c].to_numpy(float), y[c].to_numpy(float)
                bad = ~((u == v) | (np.isnan(u) & np.isnan(v)))
                if bad.any():
                    rel = np.abs(u - v)[bad] / np.maximum(np.abs(u), np.abs(v))[bad]
                    diffs.append(f"{c} ({int(bad.sum())} of {u.size} cells, max rel {np.nanmax(rel):.1e})")
            elif not x[c].astype(str).equals(y[c].astype(str)):
                diffs.append(f"{c} (text)")
        lines.append(f"  {fa.stem}: " + ("; ".join(diffs) if diffs else "values equal, formatting differs"))
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", type=Path, default=ROOT / "results", help="a finished pipeline run's results/")
    ap.add_argument("--base", default="265c707", help="the commit to compare with")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--only", default="", help="comma-separated studies (default: all)")
    ap.add_argument("--worker", nargs=2, metavar=("STUDY", "CASE"), help=argparse.SUPPRESS)
    ap.add_argument("--tree", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        print(json.dumps(_worker(a.worker[0], a.worker[1], a.tree, a.results.resolve(), a.out)))
        return 0
    studies = [s for s in CASES if not a.only or s in a.only.split(",")]
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from harness import host_line, spread

    with tempfile.TemporaryDirectory(prefix="granular_wsl_studies_") as tmp:
        base = Path(tmp) / "base"
        base.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", a.base], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(base)], input=archive, check=True)
        trees = {"base": base, "ours": ROOT}
        print(f"base {a.base} (git archive) against this tree; inputs {a.results.resolve()}; {a.rounds} rounds")
        print(host_line())
        for tag, tree in trees.items():  # warm-up: numba's cache, the files' page cache
            for s in studies:
                _run_case(tree, s, CASES[s][0], a.results.resolve(), Path(tmp) / "warm" / tag)
        cpu: dict[tuple[str, str], list[float]] = {}
        for r in range(a.rounds):
            order = ["base", "ours"] if r % 2 == 0 else ["ours", "base"]
            for s in studies:
                for tag in order:
                    total = 0.0
                    for case in CASES[s]:
                        total += _run_case(trees[tag], s, case, a.results.resolve(), Path(tmp) / "tables" / tag)["cpu_s"]
                    cpu.setdefault((s, tag), []).append(total)
            print(f"round {r + 1}: load average {os.getloadavg()[0]:.2f}", flush=True)
        print(f"\n{'study':18s} {'cases':>5s}  {'base CPU s':>22s}  {'ours CPU s':>22s}  {'base / ours':>11s}")

        def cell(x: list[float]) -> str:
            return spread(x, ".2f")

        for s in studies:
            b, o = cpu[(s, "base")], cpu[(s, "ours")]
            ratio = statistics.median(x / y for x, y in zip(b, o))
            print(f"{s:18s} {len(CASES[s]):5d}  {cell(b):>22s}  {cell(o):>22s}  {ratio:10.1f}x")
        b_all = [sum(cpu[(s, 'base')][r] for s in studies) for r in range(a.rounds)]
        o_all = [sum(cpu[(s, 'ours')][r] for s in studies) for r in range(a.rounds)]
        print(f"{'all':18s} {sum(len(CASES[s]) for s in studies):5d}  {cell(b_all):>22s}  {cell(o_all):>22s}  "
              f"{statistics.median(x / y for x, y in zip(b_all, o_all)):10.1f}x")
        print("\n" + host_line())
        print("\ntables of the last round, base against ours:")
        print("\n".join(_compare_tables(Path(tmp) / "tables" / "base", Path(tmp) / "tables" / "ours")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
