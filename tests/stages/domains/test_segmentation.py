from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from stages.domains.segmentation import (
    PlanScores,
    SceneGeometry,
    block_components,
    completeness,
    feasibility,
    fidelity,
    green_mask,
    is_faithful,
    is_one_step_feasible,
    red_mask,
    score_plan,
)

BACKGROUND = (200, 200, 200)
GREEN = (0, 200, 0)
RED = (200, 0, 0)

Box = tuple[int, int, int, int]
"""(top row, left col, height, width) in pixels."""

STEP_M = 0.05 * 2**0.5
GEOMETRY_64 = SceneGeometry(metres_per_pixel=1.6 / 64, block_side_m=0.24, max_step_m=STEP_M)
WALL_64: Box = (20, 30, 24, 5)
BLOCK_64 = 10
PATH_64 = [(27, 12), (15, 12), (5, 22), (5, 40), (15, 48), (27, 48)]

GEOMETRY_32 = SceneGeometry(metres_per_pixel=2 * 1.6 / 64, block_side_m=0.24, max_step_m=STEP_M)
WALL_32: Box = (10, 15, 12, 3)
BLOCK_32 = 5
PATH_32 = [(13, 5), (2, 5), (2, 25), (13, 25)]


def scene(
    blocks: list[tuple[int, int]], size: int = 64, wall: Box | None = WALL_64, block_side: int = BLOCK_64
) -> np.ndarray:
    image = np.empty((size, size, 3), np.uint8)
    image[:] = BACKGROUND
    if wall is not None:
        row, col, height, width = wall
        image[row : row + height, col : col + width] = RED
    for row, col in blocks:
        image[row : row + block_side, col : col + block_side] = GREEN
    return image


def walk(waypoints: list[tuple[int, int]], step: int) -> list[tuple[int, int]]:
    """Block positions moving each coordinate by at most ``step`` pixels per image through the waypoints."""
    positions = [waypoints[0]]
    for target in waypoints[1:]:
        while positions[-1] != target:
            row, col = positions[-1]
            row += int(np.clip(target[0] - row, -step, step))
            col += int(np.clip(target[1] - col, -step, step))
            positions.append((row, col))
    return positions


def plan_of(
    positions: list[tuple[int, int]],
    size: int = 64,
    wall: Box | None = WALL_64,
    block_side: int = BLOCK_64,
) -> np.ndarray:
    return np.stack([scene([position], size, wall, block_side) for position in positions])


def blurred(images: np.ndarray) -> np.ndarray:
    return np.stack([cv2.GaussianBlur(image, (3, 3), 0) for image in images])


@pytest.fixture
def clean_positions() -> list[tuple[int, int]]:
    return walk(PATH_64, step=2)


@pytest.fixture
def clean_plan(clean_positions: list[tuple[int, int]]) -> np.ndarray:
    return plan_of(clean_positions)


@pytest.fixture
def context() -> np.ndarray:
    return scene([])


@pytest.fixture
def goal(clean_positions: list[tuple[int, int]]) -> np.ndarray:
    row, col = clean_positions[-1]
    return scene([(row + 1, col + 1)])


def test_geometry_in_pixels() -> None:
    assert GEOMETRY_64.expected_block_area_px == pytest.approx(9.6**2)
    assert GEOMETRY_64.max_step_px == pytest.approx(0.05 * 2**0.5 / 0.025 + 1.0)
    assert SceneGeometry.for_image_size(32, 1.6, 0.24, STEP_M) == GEOMETRY_32


def test_masks_separate_colours() -> None:
    image = scene([(0, 0)])
    assert green_mask(image).sum() == BLOCK_64**2
    assert red_mask(image).sum() == WALL_64[2] * WALL_64[3]
    assert not (green_mask(image) & red_mask(image)).any()
    assert green_mask(np.stack([image, image])).shape == (2, 64, 64)


def test_block_components_ignore_specks() -> None:
    image = scene([(40, 5)])
    image[2:4, 2:4] = GREEN
    components = block_components(image, GEOMETRY_64)
    assert len(components) == 1
    assert components[0].area_px == 100
    assert components[0].centroid == pytest.approx((44.5, 9.5))


def test_clean_plan_scores_one(clean_plan: np.ndarray, context: np.ndarray, goal: np.ndarray) -> None:
    assert len(clean_plan) > 20
    assert score_plan(clean_plan, context, goal, GEOMETRY_64) == PlanScores(1.0, 1.0, 1.0)


def test_blurred_clean_plan_scores_one(clean_plan: np.ndarray, context: np.ndarray, goal: np.ndarray) -> None:
    scores = score_plan(blurred(clean_plan), context, blurred(goal[None])[0], GEOMETRY_64)
    assert scores == PlanScores(1.0, 1.0, 1.0)
    scores = score_plan(blurred(clean_plan), blurred(context[None])[0], goal, GEOMETRY_64)
    assert scores == PlanScores(1.0, 1.0, 1.0)


def test_two_blocks_make_one_image_unfaithful(
    clean_positions: list[tuple[int, int]], clean_plan: np.ndarray, context: np.ndarray
) -> None:
    plan = clean_plan.copy()
    plan[5] = scene([clean_positions[5], (50, 2)])
    count = len(plan)
    assert not is_faithful(plan[5], context, GEOMETRY_64)
    assert fidelity(plan, context, GEOMETRY_64) == pytest.approx((count - 1) / count)
    assert feasibility(plan, context, GEOMETRY_64) == pytest.approx((count - 3) / (count - 1))


def test_missing_and_oversized_blocks_are_unfaithful(context: np.ndarray) -> None:
    good = scene([(27, 12)])
    no_block = scene([])
    three_times_wider = scene([(20, 0)], block_side=3 * BLOCK_64)
    three_times_area = scene([(27, 5)], block_side=round(BLOCK_64 * 3**0.5))
    plan = np.stack([good, no_block, three_times_wider, three_times_area])
    assert [is_faithful(image, context, GEOMETRY_64) for image in plan] == [True, False, False, False]
    assert fidelity(plan, context, GEOMETRY_64) == pytest.approx(0.25)


def test_missing_or_moved_wall_is_unfaithful(context: np.ndarray) -> None:
    row, col, height, width = WALL_64
    plan = np.stack(
        [
            scene([(27, 12)]),
            scene([(27, 12)], wall=None),
            scene([(27, 12)], wall=(row, col + 10, height, width)),
            scene([(27, 12)], wall=(row, col, height // 3, width)),
        ]
    )
    assert fidelity(plan, context, GEOMETRY_64) == pytest.approx(0.25)


LONG_STEPS_64 = SceneGeometry(GEOMETRY_64.metres_per_pixel, block_side_m=0.24, max_step_m=0.5)


def test_block_drawn_over_wall_keeps_wall_agreement_but_is_infeasible(context: np.ndarray) -> None:
    over_wall = scene([(25, 28)])
    assert is_faithful(over_wall, context, GEOMETRY_64)
    assert feasibility(np.stack([scene([(25, 18)]), over_wall]), context, LONG_STEPS_64) == 0.0


def test_jump_through_wall_is_infeasible_even_when_short_enough(context: np.ndarray) -> None:
    long_steps = LONG_STEPS_64
    left, right = (27, 18), (27, 37)
    assert math.dist(left, right) <= long_steps.max_step_px
    through = plan_of([(27, 16), left, right, (27, 39)])
    assert feasibility(through, context, long_steps) == pytest.approx(2 / 3)
    assert not is_one_step_feasible(through[1], through[2], context, long_steps)
    above = plan_of([(2, 18), (2, 37)])
    assert feasibility(above, context, long_steps) == 1.0


def test_big_jump_is_infeasible(context: np.ndarray) -> None:
    plan = plan_of([(10, 10), (12, 10), (22, 10)])
    assert feasibility(plan, context, GEOMETRY_64) == pytest.approx(0.5)


def test_completeness_zero_when_last_image_far_from_goal(clean_plan: np.ndarray, context: np.ndarray) -> None:
    far_goal = scene([(50, 50)])
    assert completeness(clean_plan, far_goal, context, GEOMETRY_64) == 0.0
    behind_wall = scene([(27, 18)])
    assert completeness(plan_of([(27, 37)]), behind_wall, context, LONG_STEPS_64) == 0.0
    assert completeness(plan_of([(27, 37)]), scene([(27, 50)]), context, LONG_STEPS_64) == 1.0


def test_short_plans(context: np.ndarray, goal: np.ndarray) -> None:
    empty = np.zeros((0, 64, 64, 3), np.uint8)
    assert score_plan(empty, context, goal, GEOMETRY_64) == PlanScores(0.0, 0.0, 0.0)
    assert feasibility(plan_of([(5, 5)]), context, GEOMETRY_64) == 1.0
    assert feasibility(np.stack([scene([])]), context, GEOMETRY_64) == 0.0
    assert feasibility(np.stack([scene([(5, 5), (40, 5)])]), context, GEOMETRY_64) == 0.0


def scene_32(blocks: list[tuple[int, int]], wall: Box | None = WALL_32) -> np.ndarray:
    return scene(blocks, size=32, wall=wall, block_side=BLOCK_32)


def plan_32(positions: list[tuple[int, int]]) -> np.ndarray:
    return plan_of(positions, size=32, wall=WALL_32, block_side=BLOCK_32)


def test_works_at_32_pixels() -> None:
    positions = walk(PATH_32, step=1)
    plan = plan_32(positions)
    context = scene_32([])
    goal = scene_32([positions[-1]])
    assert GEOMETRY_32.max_step_px < 2.5
    assert score_plan(plan, context, goal, GEOMETRY_32) == PlanScores(1.0, 1.0, 1.0)
    assert score_plan(blurred(plan), context, goal, GEOMETRY_32) == PlanScores(1.0, 1.0, 1.0)
    assert feasibility(plan_32([(13, 9), (13, 12)]), context, GEOMETRY_32) == 0.0
    assert fidelity(np.stack([scene_32([(13, 5)], wall=None), scene_32([])]), context, GEOMETRY_32) == 0.0
