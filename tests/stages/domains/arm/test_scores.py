"""The image-based feasibility check of arm plans, on renders of hand-made plans."""

from __future__ import annotations

import numpy as np
import pytest

from stages.domains.arm.domain import ArmDomain
from stages.domains.arm.scores import (
    check_plan,
    check_plan_within,
    locate,
    pixel_to_table,
    score_plan,
    table_to_pixel,
)
from tests.helpers import NO_CONTEXT, render_states


def _render(arm: ArmDomain, states: list[list[float]]) -> np.ndarray:
    return render_states(arm, NO_CONTEXT, states)


def _held(x: float, y: float) -> list[float]:
    return [x, y, x, y]


def test_pixel_and_table_coordinates_invert_each_other() -> None:
    for xy in ([0.0, 0.6], [0.3, 0.4], [-0.35, 0.85]):
        pixel = table_to_pixel(np.array(xy), 64, 0.03)
        np.testing.assert_allclose(pixel_to_table(pixel, 64, 0.03), xy, atol=1e-9)


def test_located_positions_match_the_simulator(arm: ArmDomain) -> None:
    rng = np.random.default_rng(0)
    for _ in range(6):
        state = arm.sample_state(NO_CONTEXT, rng)
        arm.reset(NO_CONTEXT, state)
        sighting = locate(arm.render())
        truth = arm.state()
        assert sighting.block is not None and sighting.hand is not None
        assert np.hypot(*(sighting.block - truth[2:4])) < 0.04
        assert np.hypot(*(sighting.hand - truth[0:2])) < 0.05


def test_a_plan_around_the_wall_is_feasible(arm: ArmDomain) -> None:
    plan = [
        [-0.2, 0.45, -0.05, 0.42],
        [-0.1, 0.43, -0.05, 0.42],
        _held(-0.05, 0.42),
        _held(0.1, 0.42),
        _held(0.27, 0.45),
        _held(0.3, 0.6),
        _held(0.27, 0.75),
        _held(0.1, 0.78),
        _held(-0.1, 0.78),
    ]
    images = _render(arm, plan)
    result = check_plan(images)
    assert result.feasible, result.problems
    assert result.around
    scores = score_plan(images, images[-1])
    assert (scores.fidelity, scores.feasibility, scores.completeness) == (1.0, 1.0, 1.0)


def test_a_plan_that_jumps_the_wall_is_not(arm: ArmDomain) -> None:
    plan = [_held(-0.05, 0.42), _held(-0.05, 0.5), _held(-0.05, 0.7), _held(-0.1, 0.78)]
    images = _render(arm, plan)
    result = check_plan(images)
    assert not result.feasible and not result.around
    assert any("images 1-2: the hand passes through the wall" in p for p in result.problems)
    assert any("images 1-2: the block passes through the wall" in p for p in result.problems)
    scores = score_plan(images, images[-1])
    assert scores.feasibility == pytest.approx(2 / 3) and scores.completeness == 0.0


def test_a_block_moving_on_its_own_or_let_go_is_not_feasible(arm: ArmDomain) -> None:
    sliding = [[0.3, 0.4, -0.1, 0.42], [0.3, 0.45, 0.1, 0.42]]
    result = check_plan(_render(arm, sliding))
    assert not result.feasible
    assert result.problems == ["images 0-1: the block moves without being held"]
    let_go = [_held(0.1, 0.42), [0.3, 0.45, 0.1, 0.42]]
    result = check_plan(_render(arm, let_go))
    assert result.problems == ["images 0-1: the block is let go"]


def test_an_edge_may_stand_for_a_reach_grasp_and_carry_within_its_travel(arm: ArmDomain) -> None:
    reach_and_carry = [[0.0, 0.4, -0.1, 0.42], _held(-0.2, 0.45)]
    images = _render(arm, reach_and_carry)
    assert check_plan(images).problems == ["images 0-1: the block moves without being held"]
    assert check_plan_within(images).feasible, "10 cm to the block and 10 cm on fit in 30 cm"
    too_far = check_plan_within(images, steps=2)
    assert not too_far.feasible and "longer than the edge's 0.06 m" in too_far.problems[0]
    sliding = check_plan_within(_render(arm, [[0.3, 0.4, -0.1, 0.42], [0.3, 0.45, 0.1, 0.42]]))
    assert "images 0-1: the block moves with no hand at it" in sliding.problems
    across = check_plan_within(_render(arm, [_held(-0.2, 0.45), _held(-0.2, 0.75)]))
    assert "images 0-1: the way passes through the wall" in across.problems
