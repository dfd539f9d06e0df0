"""Frames with the shape turned in place: the energy model's altered negatives."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from stages.data.images import resize
from stages.domains.insertion import scores
from stages.domains.insertion.domain import InsertionDomain, encode_shape
from stages.domains.insertion.turned import turned_in_place

ELL = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]])


@pytest.fixture(scope="module")
def frames() -> Iterator[np.ndarray]:
    domain = InsertionDomain()
    images = []
    for pose in ([-0.2, 0.1, 0.0], [0.2, -0.15, 0.7], [-0.25, -0.2, 2.0]):
        domain.reset(encode_shape(ELL), np.array(pose, np.float32))
        images.append(domain.render())
    domain.close()
    yield resize(np.stack(images), 32)


def test_the_shape_is_turned_a_quarter_or_half_turn_about_its_centre(frames: np.ndarray) -> None:
    turned = turned_in_place(frames, np.random.default_rng(0))
    for before, after in zip(frames, turned, strict=True):
        original, moved = scores.single_piece(before), scores.single_piece(after)
        assert original is not None and moved is not None
        assert np.hypot(*np.subtract(original.centroid, moved.centroid)) < 1.5
        ious = scores.turn_ious(original, moved)
        assert ious[np.abs(scores.TURNS) < 0.01].item() < 0.5, "the shape was not turned"
        quarter_or_half = np.isin(np.round(np.rad2deg(scores.TURNS)), [-180.0, -90.0, 90.0])
        assert ious[quarter_or_half].max() > 0.7


def test_the_wall_and_the_table_elsewhere_are_untouched(frames: np.ndarray) -> None:
    turned = turned_in_place(frames, np.random.default_rng(1))
    for before, after in zip(frames, turned, strict=True):
        assert np.array_equal(scores.red_mask(before), scores.red_mask(after))
        untouched = ~(scores.blue_mask(before) | scores.blue_mask(after))
        changed = np.any(before != after, axis=-1) & untouched
        assert changed.sum() <= 0.5 * scores.blue_mask(before).sum()


def test_a_frame_without_a_shape_is_kept() -> None:
    table = np.full((1, 32, 32, 3), 200, np.uint8)
    assert np.array_equal(turned_in_place(table, np.random.default_rng(0)), table)
