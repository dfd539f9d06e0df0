"""The turn to the goal's orientation read from two renders, and the torques that make it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stages.control.turning import CommittedTurn
from stages.domains.insertion.domain import InsertionDomain, encode_shape
from stages.domains.insertion.goal_turn import turn_to_goal, with_turn
from stages.domains.insertion.spec import ACTION_BOUND

L_SHAPE = encode_shape(np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3, 2]]))
GOAL = np.array([0.2, 0.0, 0.3], np.float32)


def render(domain: InsertionDomain, pose: np.ndarray) -> np.ndarray:
    domain.reset(L_SHAPE, pose)
    return domain.render()


@pytest.mark.parametrize("offset", [0.5, -0.5, 1.5, -2.5, 3.0])
def test_the_turn_left_is_read_within_a_tenth_of_a_radian(domain: InsertionDomain, offset: float) -> None:
    goal = render(domain, GOAL)
    observation = render(domain, GOAL - np.array([0.0, 0.0, offset], np.float32))
    reading = turn_to_goal(observation, goal)
    assert reading is not None
    assert abs(reading.turn - offset) < 0.1 and reading.offset < 0.5


def test_the_offset_from_the_goals_position_is_read_in_cells(domain: InsertionDomain) -> None:
    goal = render(domain, GOAL)
    reading = turn_to_goal(render(domain, GOAL + np.array([0.0, 0.15, 0.0], np.float32)), goal)
    assert reading is not None
    assert abs(reading.offset - 3.0) < 0.5 and abs(reading.turn) < 0.1


def test_torques_ask_for_the_turn_and_the_force_is_kept() -> None:
    action = np.array([0.01, -0.02, 0.0, 0.0], np.float32)
    assert with_turn(action, 1.0, ACTION_BOUND).tolist() == pytest.approx([0.01, -0.02, 0.05, 0.05])
    assert with_turn(action, -0.04, ACTION_BOUND)[2:].tolist() == pytest.approx([-0.025, -0.025])


def test_a_shape_turned_most_of_a_half_turn_is_turned_onto_the_goal(domain: InsertionDomain) -> None:
    goal = render(domain, GOAL)
    state = GOAL - np.array([0.0, 0.0, 2.9], np.float32)
    observation = render(domain, state)
    turner = CommittedTurn(domain.spec.goal_turn)  # type: ignore[arg-type]
    for _ in range(60):
        action, turning = turner.adjust(np.zeros(4, np.float32), observation, goal)
        if not turning:
            break
        state = domain.step(action)
        observation = domain.render()
    left = (float(GOAL[2] - state[2]) + math.pi) % (2 * math.pi) - math.pi
    assert abs(left) < 0.2
    assert domain.distance(state, GOAL) < domain.spec.success_threshold
