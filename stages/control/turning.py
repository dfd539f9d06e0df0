"""Turning onto the goal's orientation one way, kept until the turn is done or blocked."""

from __future__ import annotations

import math
from collections.abc import Hashable

import numpy as np

from stages.domains.base import GoalTurn, TurnReading

ENGAGE_CELLS = 2.0
"""The turn starts once the agent's centre lies within this many of its cells of the goal's, or within its
own radius for a longer agent, ..."""
RELEASE_MARGIN_CELLS = 1.0
"""... and, once started, goes on while it lies within this many cells more (against flickering on and
off)."""
READ_WITHIN_CELLS = 6.0
"""Turns are read only this near the goal (reading one costs milliseconds)."""
DONE_RAD = 0.15
"""A turn this small is left to the inverse model."""
EITHER_WAY_RAD = 0.6
"""Within this of a half turn both ways are about as long: the way already taken is kept."""
WINDOW_STEPS = 5
"""Steps over which a turn must make progress ..."""
PROGRESS_RAD = 0.15
"""... of at least this much (a free step turns by up to 0.08 rad), else it is blocked (a wall, the edge)."""
PAUSE_STEPS = 40
"""After both ways were blocked, steps left to the inverse model and the planner before turning again."""


def wrapped(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def read_turn(goal_turn: GoalTurn, observation: np.ndarray, goal: np.ndarray) -> TurnReading | None:
    """The turn onto `goal`, read where the agent lies within READ_WITHIN_CELLS of it."""
    return goal_turn.measure(observation, goal, READ_WITHIN_CELLS)


def engage_reach(reading: TurnReading | None) -> float:
    """Cells from the goal's position within which a turn starts."""
    return 0.0 if reading is None else max(ENGAGE_CELLS, reading.radius)


def release_reach(reading: TurnReading | None) -> float:
    """Cells from the goal's position within which a started turn goes on."""
    return 0.0 if reading is None else engage_reach(reading) + RELEASE_MARGIN_CELLS


class CommittedTurn:
    """Replaces the inverse model's torques by the domain's measured turn to the goal, in one direction.

    Near a half turn, where the measurement may flip sign from one step to the next, the direction first
    taken is kept until the turn is done. A turn that stops making progress is blocked: it is tried the
    long way round once, and when that is blocked too, the agent is left to the inverse model and the
    planner for PAUSE_STEPS steps.
    """

    def __init__(self, goal_turn: GoalTurn) -> None:
        self.goal_turn = goal_turn
        self.reset()
        self.paused = 0

    def reset(self) -> None:
        self.direction = 0.0
        self.long_way = False
        self.history: list[float] = []

    def adjust(
        self, action: np.ndarray, observation: np.ndarray, goal: np.ndarray
    ) -> tuple[np.ndarray, bool]:
        """(the action to take, whether it turns the agent onto the goal's orientation)."""
        reading = None if self.paused else read_turn(self.goal_turn, observation, goal)
        return self.adjust_reading(action, reading)

    def adjust_reading(self, action: np.ndarray, reading: TurnReading | None) -> tuple[np.ndarray, bool]:
        """`adjust` for a turn already read from the two images (unused while paused)."""
        if self.paused:
            self.paused -= 1
            return action, False
        reach = release_reach(reading) if self.direction else engage_reach(reading)
        if reading is None or reading.offset > reach or abs(reading.turn) < DONE_RAD:
            self.reset()
            return action, False
        turn = reading.turn
        if self.blocked(turn):
            if self.long_way:
                self.reset()
                self.paused = PAUSE_STEPS
                return action, False
            self.direction, self.long_way, self.history = -self.direction, True, []
        elif not self.long_way and (self.direction == 0.0 or abs(turn) < math.pi - EITHER_WAY_RAD):
            self.direction = math.copysign(1.0, turn)
        self.history.append(turn)
        return self.goal_turn.apply(action, self.direction * self.left(turn)), True

    def left(self, turn: float) -> float:
        """How far the agent still has to turn its way (more than a half turn the long way round)."""
        ahead = self.direction * turn
        return ahead if ahead > 0 else 2 * math.pi + ahead

    def blocked(self, turn: float) -> bool:
        """Whether the last WINDOW_STEPS steps turned the agent by less than PROGRESS_RAD their way."""
        if len(self.history) < WINDOW_STEPS:
            return False
        turned = self.direction * wrapped(self.history[-WINDOW_STEPS] - turn)
        return turned < PROGRESS_RAD


class TargetTurn:
    """A committed turn onto the controller's current target image (the goal only, every waypoint, or
    every waypoint once the episode has stalled), begun anew whenever the target changes. The goal is the
    target wherever the agent lies at the goal's position, whichever waypoint the plan heads for."""

    def __init__(self, goal_turn: GoalTurn, turn_to: str) -> None:
        """`turn_to`: `goal`, `waypoint` or `stalled` (see ExecuteConfig.turn_to)."""
        self.turn = CommittedTurn(goal_turn)
        self.turn_to = turn_to
        self.target: Hashable = None

    @classmethod
    def of(cls, goal_turn: GoalTurn | None, turn_to: str) -> TargetTurn | None:
        """The turner `turn_to` asks for; None when off or the domain's agent does not turn."""
        if goal_turn is None or turn_to == "off":
            return None
        return cls(goal_turn, turn_to)

    def turns_onto_waypoints(self, stalls: int) -> bool:
        """Whether waypoints, not only the goal, are turned onto, after `stalls` stalls in the episode."""
        return self.turn_to == "waypoint" or (self.turn_to == "stalled" and stalls > 0)

    def read(self, observation: np.ndarray, goal: np.ndarray) -> TurnReading | None:
        return read_turn(self.turn.goal_turn, observation, goal)

    @staticmethod
    def near_goal(reading: TurnReading | None) -> bool:
        """Whether a reading against the goal puts the agent close enough to the goal's position for a
        turn onto the goal to go on."""
        return reading is not None and reading.offset <= release_reach(reading)

    def adjust(
        self, action: np.ndarray, target: Hashable, images: tuple[np.ndarray, np.ndarray] | None
    ) -> tuple[np.ndarray, bool]:
        """`target`: which target it is (a new one begins a new turn); `images`: the observation and the
        target's image, None where this target is not turned onto."""
        self.begin(target)
        if images is None:
            return action, False
        return self.turn.adjust(action, *images)

    def adjust_reading(
        self, action: np.ndarray, target: Hashable, reading: TurnReading | None
    ) -> tuple[np.ndarray, bool]:
        """`adjust` for a turn onto `target` already read (`read`)."""
        self.begin(target)
        return self.turn.adjust_reading(action, reading)

    def begin(self, target: Hashable) -> None:
        """A new target begins a new turn."""
        if target != self.target:
            self.target = target
            self.turn.reset()
