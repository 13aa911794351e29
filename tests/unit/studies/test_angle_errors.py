"""Contact-angle errors: the one sampler and the fold (studies.angle_errors)."""
from __future__ import annotations

import numpy as np
import pytest

from granular_wsl.studies.angle_errors import chain_seeds, fold_angle, misset_angles, uniform_errors


def test_fold_angle_maps_past_ninety_back():
    np.testing.assert_allclose(fold_angle([91.0, 90.0, 5.0, 135.0]), [89.0, 90.0, 5.0, 45.0])
    with pytest.raises(ValueError, match="half_widths_deg"):
        fold_angle([-0.5])


def test_misset_angles_fold_each_row():
    got = misset_angles([90.0, 5.0], [[1.0, -1.0], [-2.0, 3.0]])
    np.testing.assert_array_equal(got, [[89.0, 4.0], [88.0, 8.0]])
    with pytest.raises(ValueError, match="not in \\(0, 90\\]"):
        misset_angles([90.0, 5.0], [0.0, -5.0])


def test_a_chains_errors_depend_on_seed_and_index_only():
    a = uniform_errors(1.0, 20, chain_seeds(3, range(0, 6)))
    np.testing.assert_array_equal(uniform_errors(1.0, 20, chain_seeds(3, [4, 5])), a[4:6])
    assert not np.array_equal(uniform_errors(1.0, 20, chain_seeds(4, [4]))[0], a[4])
    assert np.all((a >= -1) & (a < 1)) and np.abs(a).max() > 0.9
    # the per-chain convention, written out with numpy alone: row k from SeedSequence([seed, i])
    np.testing.assert_array_equal(a[2], np.random.default_rng(np.random.SeedSequence([3, 2])).uniform(-1, 1, 20))


def test_a_block_seed_draws_the_rows_in_order_from_one_generator():
    hw = np.linspace(0.1, 2.0, 7)
    got = uniform_errors(hw, 7, np.random.SeedSequence(11), 25)
    # the block convention, written out with numpy alone (default_rng(seed) seeds SeedSequence(seed))
    want = np.random.default_rng(11).uniform(-1.0, 1.0, size=(25, 7)) * hw[None, :]
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(uniform_errors(0.5, 7, np.random.SeedSequence(11), 25),
                                  0.5 * np.random.default_rng(11).uniform(-1.0, 1.0, size=(25, 7)))
    assert np.all(np.abs(got) <= hw[None, :])


def test_half_widths_scale_the_same_unit_draws():
    seeds = chain_seeds(5, range(8))
    np.testing.assert_array_equal(uniform_errors(1.25, 9, seeds), 1.25 * uniform_errors(1.0, 9, seeds))
    np.testing.assert_array_equal(uniform_errors(0.0, 9, seeds), 0.0 * uniform_errors(1.0, 9, seeds))


@pytest.mark.parametrize("hw", [-0.1, float("nan"), [1.0, 2.0]])
def test_bad_half_widths_are_refused(hw):
    with pytest.raises(ValueError, match="half-widths"):
        uniform_errors(hw, 3, chain_seeds(0, range(2)))


def test_block_seed_needs_its_size_and_chain_seeds_their_count():
    with pytest.raises(ValueError, match="n_samples"):
        uniform_errors(1.0, 3, np.random.SeedSequence(0))
    with pytest.raises(ValueError, match="2 chain seeds"):
        uniform_errors(1.0, 3, chain_seeds(0, range(2)), n_samples=3)
