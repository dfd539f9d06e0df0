"""Obstacle geometry: exact overlap tests, the training distribution of chains, pockets and free space."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from stages.domains.obstacle import geometry as geo
from tests.helpers import U_OPEN_LEFT


def test_chain_from_shape_builds_the_joints() -> None:
    np.testing.assert_allclose(
        geo.joints_of(U_OPEN_LEFT), [[-0.4, -0.4], [0.4, -0.4], [0.4, 0.4], [-0.4, 0.4]], atol=1e-6
    )
    np.testing.assert_allclose(geo.link_lengths(U_OPEN_LEFT), [0.8, 0.8, 0.8], atol=1e-6)
    np.testing.assert_allclose(geo.turn_angles_deg(U_OPEN_LEFT), [90.0, 90.0], atol=1e-4)


def test_overlap_is_exact_at_the_capsule_surface() -> None:
    reach = geo.LINK_RADIUS + geo.BLOCK_HALF
    # beside the middle of the bottom link (y = -0.4): free just beyond its inflated capsule, not within
    assert not geo.overlaps(U_OPEN_LEFT, np.array([0.0, -0.4 - reach - 1e-4]))
    assert geo.overlaps(U_OPEN_LEFT, np.array([0.0, -0.4 - reach + 1e-4]))
    # past a rounded end, diagonally: the square's corner meets the capsule's cap
    corner_gap = geo.LINK_RADIUS / np.sqrt(2)
    outside = np.array([-0.4 - geo.BLOCK_HALF - corner_gap - 1e-4, -0.4 - geo.BLOCK_HALF - corner_gap - 1e-4])
    inside = outside + 2e-4
    assert not geo.overlaps(U_OPEN_LEFT, outside)
    assert geo.overlaps(U_OPEN_LEFT, inside)
    # a link that passes straight through the block, corners far from it
    assert geo.overlaps(U_OPEN_LEFT, np.array([0.4, 0.0]))


def test_random_contexts_are_in_the_training_range_and_on_the_table() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        context = geo.sample_context(rng)
        assert context.shape == (8,) and context.dtype == np.float32
        assert geo.in_training_range(context)
        assert np.all(np.abs(context) <= geo.JOINT_LIMIT + 1e-6)
        assert geo.end_clearance(context) >= geo.END_CLEARANCE


def test_pockets_are_common() -> None:
    rng = np.random.default_rng(1)
    share = np.mean([geo.has_pocket(geo.sample_context(rng)) for _ in range(300)])
    assert share >= 1 / 3


def test_a_pocket_fits_the_block_but_cannot_be_passed_through() -> None:
    inside = np.array([0.05, 0.0])
    assert geo.in_pocket_many(inside[None], U_OPEN_LEFT)[0]
    assert not geo.in_pocket_many(np.array([[-1.0, 0.0], [0.9, 0.0]]), U_OPEN_LEFT).any()
    # straight out through the back of the U: stopped by the middle link
    end = inside.copy()
    for _ in range(20):
        end = geo.move_block(U_OPEN_LEFT, end, np.array([0.1, 0.0]))
    assert end[0] < 0.4 - geo.LINK_RADIUS - geo.BLOCK_HALF + 1e-6


@pytest.mark.parametrize("seed", range(4))
def test_free_space_is_one_connected_region(seed: int) -> None:
    """A flood fill over block positions 0.01 apart finds every free position in one 4-connected region."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(10):
        context = geo.sample_context(rng)
        _, free = geo.free_grid(context, spacing=0.01)
        _, regions = ndimage.label(free)
        assert regions == 1, context.tolist()


def test_moves_stop_at_the_obstacle_and_slide_along_it() -> None:
    start = np.array([-0.2, -0.4 - geo.LINK_RADIUS - geo.BLOCK_HALF - 0.05], np.float32)
    moved = geo.move_block(U_OPEN_LEFT, start, np.array([0.1, 0.1]))
    assert moved[0] == pytest.approx(-0.1, abs=1e-6)
    assert moved[1] == pytest.approx(-0.4 - geo.LINK_RADIUS - geo.BLOCK_HALF, abs=1e-4)
    assert not geo.overlaps(U_OPEN_LEFT, moved)


def test_moves_stop_at_the_table_edge() -> None:
    moved = geo.move_block(U_OPEN_LEFT, np.array([1.2, -1.2], np.float32), np.array([0.1, -0.1]))
    np.testing.assert_allclose(moved, [geo.STATE_LIMIT, -geo.STATE_LIMIT], atol=1e-6)


def test_training_range_problems_name_what_is_outside() -> None:
    assert geo.training_range_problems(U_OPEN_LEFT) == []
    long_links = geo.chain_from_shape(np.array([-0.9, -0.9]), 0.0, np.full(3, 2.0), np.array([90.0, 90.0]))
    problems = geo.training_range_problems(long_links)
    assert any("link lengths" in p for p in problems) and any("joints outside" in p for p in problems)
    tight_turn = geo.chain_from_shape(np.array([-0.4, 0.0]), 0.0, np.full(3, 0.6), np.array([150.0, 10.0]))
    assert any("joint turns" in p for p in geo.training_range_problems(tight_turn))
