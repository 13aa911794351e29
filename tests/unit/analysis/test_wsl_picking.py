"""WSL picking from the eigenmodes (analysis.wsl) against the criteria written out here:
in the optical band of Eq. (6), participation number <= 4, largest weight not at an end."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from granular_wsl.analysis.wsl import optical_band, pick_wsl_from_modes
from granular_wsl.physics.chain import build_chain, local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.physics.params import Boundary, Material

ROOT = Path(__file__).resolve().parents[3]


def _criteria(paper_chain):
    modes = eigenmodes(paper_chain)
    k, m = paper_chain.k, paper_chain.mass
    cells = np.arange(0, k.size - 1, 2)  # disjoint unit cells (contacts 1-2, 3-4, ...)
    ks, kh = np.minimum(k[cells], k[cells + 1]), np.maximum(k[cells], k[cells + 1])
    f_lo = np.sqrt(2 * kh / m).min() / (2 * np.pi)  # lowest optical band bottom, Eq. (6)
    f_hi = np.sqrt(2 * (ks + kh) / m).max() / (2 * np.pi)  # highest optical band top
    p = modes.shapes**2
    pn = p.sum(axis=0) ** 2 / (p**2).sum(axis=0)
    top = np.argmax(p, axis=0) + 1
    inside = (modes.freq_hz >= f_lo) & (modes.freq_hz <= f_hi)
    wsl = inside & (pn <= 4.0) & (top != 1) & (top != paper_chain.n_particles)
    return modes, wsl, inside, pn, top


def test_picked_modes_are_exactly_those_meeting_the_criteria(paper_chain):
    modes, wsl, _, _, _ = _criteria(paper_chain)
    got = pick_wsl_from_modes(modes, local_band_edges(paper_chain))
    np.testing.assert_allclose(sorted(p.freq_hz for p in got), np.sort(modes.freq_hz[wsl]), rtol=1e-12)
    assert len(got) == 3  # the paper's three WSLs, no more


def test_the_criteria_exclude_something(paper_chain):
    # each criterion removes modes of the paper's chain, so none can be dropped silently:
    # in-band modes that are extended, and at least one mode localised at an end
    modes, wsl, inside, pn, top = _criteria(paper_chain)
    assert np.any(inside & (pn > 4.0))
    assert np.any(~inside & (pn <= 4.0)) or np.any((top == 1) | (top == paper_chain.n_particles))
    labelled = {p.label: p for p in pick_wsl_from_modes(modes, local_band_edges(paper_chain))}
    # labels run from the actuator side (energy centre), WSL1 the highest frequency
    f = [labelled[w].freq_hz for w in ("WSL1", "WSL2", "WSL3")]
    assert f[0] > f[1] > f[2]
    assert all(labelled[w].participation <= 4.0 for w in labelled)



def test_optical_band_is_lowest_f_b_to_highest_f_c():
    # the band where WSLs are looked for: from the lowest optical bottom to the highest optical
    # top of the disjoint unit cells (Eq. 6, written out as in _criteria). The paper's chain is
    # built from config.yaml as written, without the config's own checks (which use this band).
    with open(ROOT / "config.yaml") as f:
        cfg = yaml.safe_load(f)
    chain = build_chain("paper", cfg["chains"]["paper"]["angles_deg"], Material.from_config(cfg["material"]),
                        float(cfg["precompression_N"]), Boundary.from_config(cfg["boundary"]))
    k, m = chain.k, chain.mass
    cells = np.arange(0, k.size - 1, 2)
    ks, kh = np.minimum(k[cells], k[cells + 1]), np.maximum(k[cells], k[cells + 1])
    f_b, f_c = np.sqrt(2 * kh / m) / (2 * np.pi), np.sqrt(2 * (ks + kh) / m) / (2 * np.pi)
    assert f_b.max() > 1.01 * f_b.min()  # graded: the band's ends are not every cell's
    lo, hi = optical_band(local_band_edges(chain))
    np.testing.assert_allclose([lo, hi], [f_b.min(), f_c.max()], rtol=1e-12)
