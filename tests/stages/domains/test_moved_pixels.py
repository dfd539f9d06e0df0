"""Frames with one region moved far and the scene filled in where it was."""

from __future__ import annotations

import numpy as np
import pytest

from stages.domains import domain_spec
from stages.domains.moved_pixels import MIN_SHIFT, green_moved, shifted_far
from stages.domains.segmentation import green_mask

GREY = (200, 200, 200)
GREEN = (30, 180, 30)


def scene_with_block(row: int, col: int, side: int = 32) -> np.ndarray:
    image = np.full((side, side, 3), GREY, np.uint8)
    image[row : row + 3, col : col + 3] = GREEN
    return image


def centre(mask: np.ndarray) -> np.ndarray:
    rows, cols = np.nonzero(mask)
    return np.array([rows.mean(), cols.mean()])


@pytest.mark.parametrize("corner", [(0, 0), (14, 14), (29, 29), (0, 29)])
def test_the_region_moves_far_whole_and_the_background_is_filled(corner: tuple[int, int]) -> None:
    images = np.stack([scene_with_block(*corner)] * 6)
    moved = green_moved(images, np.random.default_rng(0))
    before, after = green_mask(images), green_mask(moved)
    for i in range(len(images)):
        assert after[i].sum() == before[i].sum() == 9
        assert np.hypot(*(centre(after[i]) - centre(before[i]))) >= MIN_SHIFT * 32 - 1
        assert np.abs(moved[i][~after[i]].astype(int) - GREY).max() <= 3


def test_frames_without_the_region_are_kept() -> None:
    empty = np.full((2, 16, 16, 3), GREY, np.uint8)
    assert np.array_equal(shifted_far(empty, green_mask, np.random.default_rng(0)), empty)


def test_what_lies_in_front_stays() -> None:
    image = scene_with_block(10, 10)
    image[11, 11] = (200, 30, 30)
    front = lambda images: np.all(images == (200, 30, 30), axis=-1)  # noqa: E731
    moved = shifted_far(image[None], green_mask, np.random.default_rng(3), front=front)[0]
    assert tuple(moved[11, 11]) == (200, 30, 30)


@pytest.mark.parametrize("name", ["wall", "obstacle", "maze"])
def test_the_green_agent_domains_rank_against_the_agent_moved(name: str) -> None:
    images = np.stack([scene_with_block(5, 5), scene_with_block(20, 8)])
    copies = domain_spec(name).sensitivity_copies
    (agent,) = copies
    assert agent == ("ball" if name == "maze" else "agent")
    expected = green_moved(images, np.random.default_rng(4))
    assert np.array_equal(copies[agent](images, np.random.default_rng(4)), expected)
