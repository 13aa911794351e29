"""The gate on systems that are not the paper's: physics checks of pipeline.validity through
validate_config, the same refusals in the library (pipeline.scene), the on-disk cache that keeps
a no-op Snakemake call fast, and the paper's numbers only beside the paper's system."""
from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from wfcopy import ROOT, SCHEMA, tiny_config

from granular_wsl.physics.chain import build_chain, chain_table
from granular_wsl.physics.motion import WEAK_DRIVE_OVERLAP_FRACTION, Model, smallest_static_overlap
from granular_wsl.physics.params import Boundary, Material
from granular_wsl.pipeline.config import ConfigError, resolve_scene, validate_config
from granular_wsl.pipeline.scene import chain_for_scene, excitation_for_scene, paper_comparison
from granular_wsl.pipeline.simulation import run_scene
from granular_wsl.studies import experiment as ex

STEEL = {"density": 7800.0, "youngs_modulus": 2.0e+11, "poisson_ratio": 0.3, "radius": 9.5e-3, "height": 1.0e-2}


def _problems(cfg) -> str:
    with pytest.raises(ConfigError) as err:
        validate_config(cfg, SCHEMA)
    return str(err.value)


def _steel_config(n_particles: int = 41, f0: float = 20.0) -> dict:
    """The tiny config on steel with a chain of ``n_particles`` (alternating 90/30 deg) and F0."""
    cfg = tiny_config()
    cfg["material"] = dict(STEEL)
    cfg["precompression_N"] = f0
    cfg["chains"]["steel"] = {"angles_deg": ([90.0, 30.0] * n_particles)[: n_particles - 1]}
    for s in ("tiny_chirp", "tiny_pulse"):
        cfg["scenes"][s]["chain"] = "steel"
    cfg["scenes"]["tiny_pulse"]["excitation"]["f_center_hz"] = 1.5e4  # a uniform dimer has no WSL
    return cfg


def test_F0_1e9_is_refused_for_every_chain():
    cfg = tiny_config()
    cfg["precompression_N"] = 1.0e9
    msg = _problems(cfg)
    for chain in ("paper", "dimer", "tiny"):
        assert f"chains.{chain}: the static overlap at F0 = 1e+09 N is 0.357 m at 90 deg" in msg, msg
    assert "Fix: lower precompression_N to <= 4e+03 N" in msg


def test_steel_chain_is_checked_with_its_own_bound():
    # steel is stiffer (E* 2.4x quartz): its ellipse is shorter, 1.2 deg is inside its bound on a
    # 10 mm cylinder at 20 N, 0.6 deg is not
    cfg = _steel_config()
    cfg["chains"]["steel"]["angles_deg"][3] = 1.2
    validate_config(copy.deepcopy(cfg), SCHEMA)
    cfg["chains"]["steel"]["angles_deg"][3] = 0.6
    msg = _problems(cfg)
    assert "(1 problem)" in msg and "chains.steel: contact 4 at 0.6 deg" in msg and "F0 = 20 N" in msg


def _scene(cfg: dict, name: str) -> tuple[dict, pd.DataFrame]:
    sc = resolve_scene(cfg, name)
    chain = build_chain(sc["chain"], cfg["chains"][sc["chain"]]["angles_deg"], Material.from_config(cfg["material"]),
                        float(cfg["precompression_N"]), Boundary.from_config(cfg["boundary"]))
    return sc, pd.DataFrame(chain_table(chain, "approx"))


def test_library_refuses_an_unreachable_force_target():
    # 0.55 N on a 196-particle steel chain over a 2 ms record: the gain would be ~0 and the
    # amplitude ~1e4 m; excitation_for_scene (the simulate job's) refuses with the fix, as the gate does
    cfg = validate_config(_steel_config(196), SCHEMA)
    cfg["scenes"]["tiny_chirp"]["excitation"]["amplitude"] = {"max_force_N": 0.55}
    cfg["scenes"]["tiny_chirp"]["duration_s"] = cfg["scenes"]["tiny_chirp"]["excitation"]["sweep_s"] = 2.0e-3
    sc, table = _scene(cfg, "tiny_chirp")
    chain = chain_for_scene(sc, table)
    with pytest.raises(ValueError, match=r"scenes.tiny_chirp.excitation.amplitude.max_force_N: .*record is 0.002 s"):
        excitation_for_scene(sc, chain, Model())
    msg = _problems(cfg)
    assert "(1 problem)" in msg and "Fix: a duration_s of at least" in msg


def test_library_refuses_a_strong_drive_unless_the_scene_asks_for_it():
    cfg = validate_config(_steel_config(21), SCHEMA)
    sc, table = _scene(cfg, "tiny_pulse")
    chain = chain_for_scene(sc, table)
    big = 2 * WEAK_DRIVE_OVERLAP_FRACTION * smallest_static_overlap(chain)
    sc["excitation"]["amplitude"] = {"displacement_m": big}
    with pytest.raises(ValueError, match=r"is 0.2 of the smallest static overlap.*strongly_nonlinear: true"):
        excitation_for_scene(sc, chain, Model())
    sc["excitation"]["strongly_nonlinear"] = True
    exc, info = excitation_for_scene(sc, chain, Model())
    assert exc.amplitude_m == big and info["drive_overlap_ratio"] == pytest.approx(0.2)


def test_memory_of_the_output_against_the_machine(monkeypatch):
    # duration_s: 40 typed for 40 ms on the paper's chain: 4e7 samples of 21 particles, 14.4 GB
    cfg = tiny_config()
    cfg["scenes"]["chirp"]["duration_s"] = 40.0
    monkeypatch.setenv("GRANULAR_WSL_MEMORY_BYTES", "16e9")
    msg = _problems(cfg)
    assert "scenes.chirp.duration_s = 40 s: its output holds 4e+07 samples" in msg and "14.4 GB" in msg
    assert "more than 0.25 of this machine's 16 GB" in msg and "(<= 3.6e-06 s fits)" in msg


@pytest.mark.slow
def test_the_gate_reads_its_cache_on_a_no_op(tmp_path):
    """A second validation of an unchanged config (a no-op Snakemake call) reads the linear-response
    results back: it loads none of scipy.signal/linalg/special and takes a fraction of the first."""
    env = {**os.environ, "GRANULAR_WSL_CACHE": str(tmp_path / "cache")}
    code = ("import sys, time, yaml; t = time.perf_counter(); "
            "from granular_wsl.pipeline.config import validate_config; "
            f"validate_config(yaml.safe_load(open({str(ROOT / 'config.yaml')!r})), {str(SCHEMA)!r}); "
            "import json; print(json.dumps([time.perf_counter() - t, "
            "[m for m in ('scipy.signal', 'scipy.linalg', 'scipy.special') if m in sys.modules]]))")
    runs = []
    for _ in range(2):
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        runs.append((time.perf_counter() - t0, *json.loads(r.stdout)))
    (_, first, _), (_, second, loaded) = runs
    assert loaded == [], loaded
    assert second < 0.5 * first, runs
    # one file per scene on a chain known before any job (the paper's five; the designs are fitted)
    assert len(list((tmp_path / "cache" / "checks").glob("scene-*.json"))) == 5


# ------------------------------------------------------------------------------------ group 5
def test_paper_numbers_only_beside_the_papers_system():
    cfg = validate_config(_steel_config(41), SCHEMA)
    ref = ROOT / "data_ref"
    steel = paper_comparison(resolve_scene(cfg, "tiny_chirp"), cfg["chains"]["steel"]["angles_deg"], ref)
    assert not steel["applies"]
    assert "its chain (41 particles) is not the paper's (21 particles" in steel["reason"]
    assert "material.density = 7800, the paper's is 2187" in steel["reason"] and "F0 = 20 N" in steel["reason"]
    assert "Set scenes.tiny_chirp.paper_ref to compare anyway" in steel["reason"]
    paper = validate_config(tiny_config(), SCHEMA)
    chirp = paper_comparison(resolve_scene(paper, "chirp"), paper["chains"]["paper"]["angles_deg"], ref)
    assert chirp == {"applies": True, "reason": "scenes.chirp.paper_ref = numerical"}
    same = paper_comparison(resolve_scene(paper, "chirp_linearised"), paper["chains"]["paper"]["angles_deg"], ref)
    assert same["applies"] and "the paper's chain, material and F0" in same["reason"]
    design = paper_comparison(resolve_scene(paper, "chirp_linear"), None, ref)
    assert not design["applies"] and "its chain is a design" in design["reason"]


def test_comparison_table_leaves_the_papers_columns_empty_with_the_reason():
    peak = ex.WSLPeak(label="WSL1", freq_hz=1.5e4, freq_uncertainty_hz=12.5, peak_particles=(3, 4),
                      participation=1.5, centre_particle=3.5)
    paper = ex.paper_reference(pd.read_csv(ROOT / "data_ref" / "wsl_frequencies.csv", comment="#"))
    t = ex.comparison_table([peak], [peak], None, paper_comparison="not the paper's system (...)")
    assert np.isnan(t[list(ex.PAPER_COLUMNS)].to_numpy(float)).all()
    assert list(t["paper_comparison"]) == ["not the paper's system (...)"]
    t = ex.comparison_table([peak], [peak], paper, paper_comparison="scenes.x.paper_ref = numerical")
    assert t.loc[0, "paper_sim_freq_hz"] == 20420.0


def _impact_config(velocity: float, **extra) -> dict:
    """The steel config with a scene ``hit``: an impact on the steel chain, space-time map only."""
    cfg = _steel_config(21)
    cfg["scenes"]["hit"] = {"chain": "steel", "duration_s": 1.0e-3, "products": ["spacetime"],
                            "excitation": {"kind": "impact", "velocity_m_per_s": velocity, **extra}}
    return cfg


def test_an_impact_scene_passes_the_gate_and_runs_from_its_config():
    cfg = validate_config(_impact_config(1e-4), SCHEMA)
    sc, table = _scene(cfg, "hit")
    assert sc["excitation"] == {"kind": "impact", "velocity_m_per_s": 1e-4, "strongly_nonlinear": False}
    sim, attrs = run_scene(sc, table)
    assert sim.v[0, 0] == 1e-4 and not sim.u0.any()
    assert attrs["excitation_kind"] == "impact" and attrs["amplitude_m"] == 0.0
    assert 0 < attrs["drive_overlap_ratio"] < WEAK_DRIVE_OVERLAP_FRACTION
    assert attrs["error_estimate"] < 1e-6


def test_an_impact_scene_is_refused_with_another_kinds_keys_or_products_or_too_hard():
    msg = _problems(_impact_config(1e-4, amplitude={"displacement_m": 1e-9}))
    assert "scenes.hit.excitation" in msg and "amplitude" in msg
    cfg = _impact_config(1e-4)
    cfg["scenes"]["hit"]["products"] = ["spacetime", "bloch"]
    assert "scenes.hit.products: 'bloch' needs excitation.kind in ['chirp', 'gmsp'], the scene has 'impact'" in _problems(cfg)
    # 1 m/s on a 20 N chain of steel: displacement scale v/omega_max far above the static overlap
    msg = _problems(_impact_config(1.0))
    assert "scenes.hit.excitation: the impact excitation's displacement scale" in msg
    assert "set scenes.hit.excitation.strongly_nonlinear: true" in msg
    validate_config(_impact_config(1.0, strongly_nonlinear=True), SCHEMA)
