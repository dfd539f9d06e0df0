"""Insertion plan scores on rendered frames and on hand-edited images."""

from __future__ import annotations

import numpy as np
import pytest

from stages.data.images import resize
from stages.domains.insertion import scores
from stages.domains.insertion.domain import InsertionDomain, encode_shape

ELL = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1]])
BLOCKY = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0], [2, 1]])


def _render(domain: InsertionDomain, cells: np.ndarray, pose: list[float], size: int = 32) -> np.ndarray:
    domain.reset(encode_shape(cells), np.array(pose, np.float32))
    return resize(domain.render(), size)


def _walk(domain: InsertionDomain, cells: np.ndarray, start: list[float], push: list[float], size: int = 32):
    domain.reset(encode_shape(cells), np.array(start, np.float32))
    frames = [domain.render()]
    for _ in range(8):
        domain.step(np.array(push))
        frames.append(domain.render())
    return resize(np.stack(frames), size)


@pytest.mark.parametrize("size", [32, 64])
def test_a_real_trajectory_scores_full_marks(domain: InsertionDomain, size: int) -> None:
    context = _render(domain, ELL, [0.2, -0.2, 1.0], size)
    plan = _walk(domain, ELL, [-0.25, 0.2, 0.3], [0.03, -0.02, 0.02, 0.0], size)
    assert scores.fidelity(plan, context) == 1.0
    assert scores.feasibility(plan, context) == 1.0
    assert scores.completeness(plan[:-1], plan[-1], context) == 1.0


def test_a_different_shape_is_not_faithful(domain: InsertionDomain) -> None:
    context = _render(domain, ELL, [0.2, -0.2, 1.0])
    assert scores.fidelity(_render(domain, BLOCKY, [-0.2, 0.2, 0.4])[None], context) == 0.0


def test_no_piece_two_pieces_and_a_piece_on_the_wall_are_not_faithful(domain: InsertionDomain) -> None:
    context = _render(domain, ELL, [0.2, -0.2, 1.0])
    image = _render(domain, ELL, [-0.2, 0.2, 0.0])
    empty = image.copy()
    empty[scores.blue_mask(image)] = [217, 217, 217]
    doubled = image.copy()
    blue = scores.blue_mask(image)
    doubled[:, 20:30][blue[:, 2:12]] = image[:, 2:12][blue[:, 2:12]]
    on_wall = context.copy()
    rows, cols = np.nonzero(scores.red_mask(context))
    on_wall[rows[:12], cols[:12]] = [25, 64, 230]
    for bad in (empty, doubled, on_wall):
        assert scores.fidelity(bad[None], context) == 0.0
    assert scores.fidelity(image[None], context) == 1.0


def test_jumps_and_big_turns_are_not_one_step(domain: InsertionDomain) -> None:
    context = _render(domain, ELL, [0.2, -0.2, 1.0])
    wall = scores.red_mask(context)
    here = _render(domain, ELL, [-0.2, 0.2, 0.0])
    assert scores.is_one_step(here, _render(domain, ELL, [-0.17, 0.2, 0.05]), wall)
    assert not scores.is_one_step(here, _render(domain, ELL, [-0.2, 0.05, 0.0]), wall)
    assert not scores.is_one_step(here, _render(domain, ELL, [-0.2, 0.2, 1.2]), wall)


def test_a_centre_path_through_the_wall_crosses_it_and_one_through_the_opening_does_not(
    domain: InsertionDomain,
) -> None:
    wall = scores.red_mask(_render(domain, ELL, [0.2, -0.2, 1.0], 64))
    left, right = domain.world_to_pixel(np.array([[-0.04, 0.25], [0.04, 0.25]]))
    assert scores.crosses_wall(tuple(left), tuple(right), wall)
    left, right = domain.world_to_pixel(np.array([[-0.04, 0.0], [0.04, 0.0]]))
    assert not scores.crosses_wall(tuple(left), tuple(right), wall)


def test_empty_and_single_plans(domain: InsertionDomain) -> None:
    context = _render(domain, ELL, [0.2, -0.2, 1.0])
    empty = np.zeros((0, 32, 32, 3), np.uint8)
    assert scores.fidelity(empty, context) == 0.0
    assert scores.feasibility(empty, context) == 0.0
    assert scores.completeness(empty, context, context) == 0.0
    assert scores.feasibility(context[None], context) == 1.0
