"""Frames with the block moved and the arm left as it is: the arm's altered negatives."""

from __future__ import annotations

import numpy as np
import pytest

from stages.data.images import resize
from stages.domains import domain_spec
from stages.domains.arm.domain import ArmDomain
from stages.domains.arm.geometry import block_blocked
from stages.domains.arm.moved import MIN_SHIFT_M, block_moved, hand_moved
from stages.domains.arm.scores import blue_mask, green_mask, locate
from tests.helpers import NO_CONTEXT, render_states

HELD = [[0.2, 0.45, 0.2, 0.45], [-0.25, 0.75, -0.25, 0.75]]
FREE = [[0.25, 0.75, -0.2, 0.45], [-0.3, 0.45, 0.1, 0.8]]


@pytest.fixture(scope="module")
def frames(arm: ArmDomain) -> np.ndarray:
    return render_states(arm, NO_CONTEXT, HELD + FREE)


@pytest.mark.parametrize("size", [64, 32])
def test_the_block_moves_and_the_gripper_stays(frames: np.ndarray, size: int) -> None:
    images = resize(frames, size) if size != frames.shape[1] else frames
    for seed in range(3):
        moved = block_moved(images, np.random.default_rng(seed))
        for before, after in zip(images, moved, strict=True):
            seen, changed = locate(before), locate(after)
            assert seen.block is not None and changed.block is not None
            assert np.hypot(*(changed.block - seen.block)) > MIN_SHIFT_M - 0.03
            assert not block_blocked(changed.block)
            gripper = blue_mask(before)
            assert np.array_equal(before[gripper], after[gripper])
            assert seen.hand is not None and changed.hand is not None
            assert np.hypot(*(changed.hand - seen.hand)) < 0.02


def test_a_held_block_is_put_down_away_from_the_hand(frames: np.ndarray) -> None:
    moved = block_moved(frames[: len(HELD)], np.random.default_rng(0))
    assert all(locate(after).apart for after in moved)


def test_some_free_blocks_go_into_the_hand_and_some_elsewhere(frames: np.ndarray) -> None:
    free = np.repeat(frames[len(HELD) :], 8, axis=0)
    held = [locate(after).held for after in block_moved(free, np.random.default_rng(0))]
    assert 0 < sum(held) < len(held)


def test_a_frame_without_a_block_is_kept() -> None:
    table = np.full((1, 32, 32, 3), 200, np.uint8)
    assert np.array_equal(block_moved(table, np.random.default_rng(0)), table)


def test_the_arm_spec_alters_frames_by_moving_the_block(frames: np.ndarray) -> None:
    altered = domain_spec("arm").altered
    assert altered is not None
    expected = block_moved(frames, np.random.default_rng(5))
    assert np.array_equal(altered(frames, np.random.default_rng(5)), expected)


@pytest.mark.parametrize("size", [64, 32])
def test_the_hand_moves_and_the_block_stays(frames: np.ndarray, size: int) -> None:
    images = resize(frames, size) if size != frames.shape[1] else frames
    moved = hand_moved(images, np.random.default_rng(1))
    for before, after in zip(images, moved, strict=True):
        seen, changed = locate(before), locate(after)
        assert seen.hand is not None and changed.hand is not None
        assert np.hypot(*(changed.hand - seen.hand)) > 0.1
        block = green_mask(before)
        assert np.array_equal(before[block], after[block])


def test_the_arm_spec_ranks_successors_against_the_block_and_the_hand_moved(frames: np.ndarray) -> None:
    copies = domain_spec("arm").sensitivity_copies
    assert set(copies) == {"block", "hand"}
    expected = hand_moved(frames, np.random.default_rng(2))
    assert np.array_equal(copies["hand"](frames, np.random.default_rng(2)), expected)
