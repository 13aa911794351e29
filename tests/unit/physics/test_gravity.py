"""Gravity option (claim audit, docs/paper_notes.md 12): static forces, overlaps, band edges."""
from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT

from granular_wsl.physics import gravity
from granular_wsl.physics.chain import local_band_edges
from granular_wsl.physics.linear import eigenmodes
from granular_wsl.pipeline.io import read_csv


def test_static_forces_balance_each_particles_weight(paper_chain):
    # Newton on each particle at rest: the spring below pushes up by its weight more than the
    # spring above pushes down. Particle 1 sits on the actuator spring, particle N under the wall.
    g = 9.81
    Fa, Fj, Fe = gravity.static_forces(paper_chain, g)
    below = np.concatenate(([Fa], Fj))
    above = np.concatenate((Fj, [Fe]))
    assert below - above == pytest.approx(np.full(paper_chain.n_particles, paper_chain.mass * g), rel=1e-12)
    assert Fe == paper_chain.precompression_N  # the static sensor sits at the top


def test_zero_gravity_gives_back_the_uniform_chain(paper_chain):
    st = gravity.gravity_state(paper_chain, 0.0)
    np.testing.assert_allclose(st.delta_m, paper_chain.delta, rtol=1e-14)
    np.testing.assert_allclose(st.k_N_per_m, paper_chain.k, rtol=1e-14)
    np.testing.assert_allclose(eigenmodes(gravity.loaded_chain(paper_chain, 0.0)).freq_hz,
                               eigenmodes(paper_chain).freq_hz, rtol=1e-12)


def test_stiffness_equivalent_chain_reproduces_any_profile(paper_chain):
    k = np.linspace(1e7, 5e7, paper_chain.beta.size)
    np.testing.assert_allclose(gravity.stiffness_equivalent_chain(paper_chain, k).k, k, rtol=1e-13)
    with pytest.raises(ValueError, match="stiffness profile"):
        gravity.stiffness_equivalent_chain(paper_chain, k[:-1])


def test_loaded_overlaps_follow_hertz_at_each_force(paper_chain):
    st = gravity.gravity_state(paper_chain)
    # F_j = beta_j delta_j^(3/2) (Eq. 1) at the gravity-loaded force of each contact
    np.testing.assert_allclose(paper_chain.beta * st.delta_m**1.5, st.force_contacts_N, rtol=1e-12)


def test_bottom_cell_band_edges_follow_the_one_sixth_power(paper_chain):
    # the bottom cell's soft contact (contact 1, 90 deg) carries N-1 particle weights; its
    # acoustic edge sqrt(2 k_s/m) moves by (F_1/F0)^(1/6) - 1 exactly
    audit = gravity.gravity_audit(paper_chain)
    assert audit["band_edge_change_bottom_cell"] == pytest.approx(audit["band_edge_scaling_prediction"], rel=1e-9)
    loaded = local_band_edges(gravity.loaded_chain(paper_chain))
    nominal = local_band_edges(paper_chain)
    assert np.all(loaded["f_c_hz"] >= nominal["f_c_hz"])  # gravity only adds compression


def test_paper_gravity_claims(paper_chain):
    claims = read_csv(ROOT / "data_ref" / "claims.csv").set_index("claim")["paper_value"]
    audit = gravity.gravity_audit(paper_chain)
    # "about 2 %": 21 weights of 0.098 N on 100 N, confirmed within a tenth of itself
    assert audit["extra_force_actuator"] == pytest.approx(claims["gravity_extra_static_force_bottom"], rel=0.1)
    # "1.1 % in band edges" is not reproduced: F^(1/6) turns 2 % into ~0.33 %
    assert audit["band_edge_change_max"] < 0.5 * claims["gravity_band_edge_variation"]
    assert audit["band_edge_change_max"] == pytest.approx((1 + audit["extra_force_bottom_contact"]) ** (1 / 6) - 1, rel=1e-6)


def test_negative_gravity_is_refused(paper_chain):
    with pytest.raises(ValueError, match="gravity_m_per_s2"):
        gravity.static_forces(paper_chain, -9.81)
