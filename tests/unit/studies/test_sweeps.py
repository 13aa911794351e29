"""Angle-tolerance and drive-amplitude studies (sweeps.py)."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.analysis.wsl_tracking import wsl_reference
from granular_wsl.integrate import Solver
from granular_wsl.physics.motion import Model
from granular_wsl.studies import sweeps


def test_wsl_reference_matches_paper_particles(paper_chain, paper_wsl):
    ref = wsl_reference(paper_chain)
    num = paper_wsl[paper_wsl["source"] == "numerical"].set_index("label")
    for label in ("WSL1", "WSL2"):
        expected = tuple(int(p) for p in str(num.loc[label, "peak_particles"]).split(";"))
        assert ref.peak_particles[ref.index(label)] == expected
        # our model vs the paper's numerics: 0.2 % (the paper's model details, e.g. rounding)
        assert ref.freq_hz[ref.index(label)] == pytest.approx(num.loc[label, "freq_hz"], rel=2e-3)


def test_ringdown_frequency_recovers_a_damped_sine():
    t = np.arange(0, 6e-3, 1e-6)
    f = 20_123.4
    v = np.zeros((t.size, 3))
    v[:, 1] = np.exp(-t / 25e-3) * np.sin(2 * np.pi * f * t)
    v[:, 2] = 0.5 * v[:, 1]
    got, frac, pn = sweeps.ringdown_frequency(t, v, 2e-3, 20_000.0, (2, 3))
    assert got == pytest.approx(f, abs=1.0)  # 4 ms record, 8x zero padding, parabola: << 250 Hz bin
    assert frac == pytest.approx(1.0)


@pytest.fixture(scope="module")
def weak_and_strong(paper_chain):
    ref = wsl_reference(paper_chain)
    model = Model("hertz", 12.5e-3)
    solver = Solver("DOP853", 1e-8, 1e-8, 1e-6)
    return [sweeps.amplitude_point(paper_chain, ref, "WSL1", a, model, solver, 0.82e-3, 4e-3)
            for a in (4e-9, 2e-7, 4e-7)]


def test_weak_drive_rings_at_the_linear_eigenfrequency(weak_and_strong):
    p = weak_and_strong[0]
    assert p["freq_hz"] == pytest.approx(p["freq_linear_hz"], abs=2.0)  # identity at 3.8 nm drive
    assert p["max_tensile_strain"] < 0.01 and p["open_fraction"] == 0.0


def test_hertz_softening_is_quadratic_in_amplitude(weak_and_strong):
    _, a, b = weak_and_strong
    assert a["rel_shift_vs_linear"] < 0 and b["rel_shift_vs_linear"] < a["rel_shift_vs_linear"]
    # doubling the drive quadruples the shift (Lindstedt: dw/w ~ -X^2/24), within 15 %
    assert b["rel_shift_vs_linear"] / a["rel_shift_vs_linear"] == pytest.approx(4.0, rel=0.15)
    # same order as the single-contact estimate at the largest strain (one contact of several)
    est = sweeps.landau_shift(b["max_tensile_strain"])
    assert 0.2 < b["rel_shift_vs_linear"] / est < 1.5
    assert b["max_tensile_strain"] / a["max_tensile_strain"] == pytest.approx(2.0, rel=0.1)


def test_the_compiled_integrator_gives_the_sweeps_rows_within_solver_error(paper_chain, weak_and_strong):
    # config.yaml's sweeps integrate with dop853-numba; at a drive where contact 2 opens (1.2 um:
    # the right-hand side of Eq. 4 is not smooth there) its row equals SciPy DOP853's to well
    # inside either's own error at rtol 1e-8, which against rtol 1e-12 is below 1e-6 for these
    # columns (measured 1.5e-7 to 7.8e-7; the two agree to 7.6e-8), and to rounding (1e-12) where contacts stay closed
    ref = wsl_reference(paper_chain)
    model, compiled = Model("hertz", 12.5e-3), Solver("dop853-numba", 1e-8, 1e-8, 1e-6)
    weak = sweeps.amplitude_point(paper_chain, ref, "WSL1", 4e-9, model, compiled, 0.82e-3, 4e-3)
    for k in ("freq_hz", "pair_energy_fraction", "max_tensile_strain"):
        assert weak[k] == pytest.approx(weak_and_strong[0][k], rel=1e-12), k
    opening = [sweeps.amplitude_point(paper_chain, ref, "WSL1", 1.2e-6, model, s, 0.82e-3, 4e-3)
               for s in (compiled, Solver("DOP853", 1e-8, 1e-8, 1e-6))]
    assert opening[0]["open_fraction"] > 0 and opening[0]["open_fraction"] == opening[1]["open_fraction"]
    for k in ("freq_hz", "pair_energy_fraction", "participation", "max_tensile_strain", "max_compressive_strain"):
        assert opening[0][k] == pytest.approx(opening[1][k], rel=1e-6), k


def test_opening_amplitude_estimates():
    est = sweeps.opening_amplitude([1e-9, 5e-7, 1e-6], [0.001, 0.6, 1.2])
    assert est["linear_estimate_m"] == pytest.approx(1e-6)
    assert est["interpolated_m"] == pytest.approx(5e-7 + 5e-7 * (0.4 / 0.6))
    assert np.isnan(sweeps.opening_amplitude([1e-9, 2e-9], [0.1, 0.2])["interpolated_m"])


def _dry_run(wd, *args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "snakemake", "-n", "--cores", "1", "--nolock", *args], cwd=wd,
                          capture_output=True, text=True, timeout=300)


def _job_counts(stdout):
    counts, on = {}, False
    for line in stdout.splitlines():
        if line.startswith("Job stats"):
            on = True
            continue
        parts = line.split()
        if on and len(parts) == 2 and parts[1].isdigit():
            counts[parts[0]] = int(parts[1])
        elif on and parts and parts[0] == "total":
            break
    return counts


@pytest.mark.slow
def test_sweeps_are_paramspaces_with_a_full_size_switch(tmp_path):
    import shutil

    from conftest import ROOT

    for item in ("Snakefile", "workflow", "data_ref", "config.yaml"):
        src = ROOT / item
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp_path / item)
    targets = ["results/tables/angle_tolerance.csv", "results/tables/amplitude_sweep.csv"]
    small = _dry_run(tmp_path, *targets)
    assert small.returncode == 0, small.stderr[-2000:]
    full = _dry_run(tmp_path, *targets, "--configfile", "workflow/config/sweeps_full_size.yaml")
    assert full.returncode == 0, full.stderr[-2000:]
    import yaml

    grids = yaml.safe_load((ROOT / "workflow/schemas/sweeps.schema.yaml").read_text())["properties"]
    fa = grids["angle_tolerance"]["properties"]["full"]["default"]
    fm = grids["amplitude"]["properties"]["full"]["default"]
    got = _job_counts(full.stdout)
    # one job per Paramspace row: (half_width, batch of batch_size chains) and (WSL, drive)
    assert got["sweep_angle_tolerance"] == len(fa["half_widths_deg"]) * -(-fa["n_samples"] // fa["batch_size"])
    assert got["sweep_amplitude"] == len(fm["wsl"]) * len(fm["drives"])
    assert _job_counts(small.stdout)["sweep_amplitude"] < got["sweep_amplitude"]
