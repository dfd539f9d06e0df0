"""Turning onto the goal's orientation one way, kept until the turn is done."""

from __future__ import annotations

import math

import numpy as np

from stages.domains.base import GoalTurn

DONE_RAD = 0.15
"""A turn this small is left to the inverse model."""
EITHER_WAY_RAD = 0.6
"""Within this of a half turn both ways are about as long: the way already taken is kept."""


class CommittedTurn:
    """Replaces the inverse model's torques by the domain's measured turn to the goal, in one direction:
    near a half turn, where the measurement may flip sign from one step to the next, the direction first
    taken is kept until the turn is done."""

    def __init__(self, goal_turn: GoalTurn) -> None:
        self.goal_turn = goal_turn
        self.direction = 0.0

    def adjust(
        self, action: np.ndarray, observation: np.ndarray, goal: np.ndarray
    ) -> tuple[np.ndarray, bool]:
        """(the action to take, whether it turns the agent onto the goal's orientation)."""
        turn = self.goal_turn.measure(observation, goal)
        if turn is None or abs(turn) < DONE_RAD:
            self.direction = 0.0
            return action, False
        if self.direction == 0.0 or abs(turn) < math.pi - EITHER_WAY_RAD:
            self.direction = math.copysign(1.0, turn)
        return self.goal_turn.apply(action, self.direction * abs(turn)), True
