"""The turn left between the shape in an observation and the shape in the goal image, read from pixels.

A half turn either way is as good, and a regressed inverse model averages the two ways to no torque at all;
the controller's `turn_to` asks for this turn instead, once the shape lies at the goal's (or a waypoint's)
position.
"""

from __future__ import annotations

import math

import numpy as np

from stages.domains.base import GoalTurn, TurnReading
from stages.domains.insertion.scores import TURNS, Piece, cell_area_px, single_piece, turn_ious

IOU_SLACK = 0.05
"""Turns whose overlap is within this of the best one are as good (the shape's symmetries); the shortest
of them is taken."""
TURN_PER_STEP_RAD = 0.08
"""The turn of one step with both torques at the bound."""


def turn_to_goal(observation: np.ndarray, goal: np.ndarray, within: float = math.inf) -> TurnReading | None:
    """The counter-clockwise turn (radians) that lays the observation's shape onto the goal's, and how many
    cells apart their centres lie; None where either image has no single shape or the centres lie more
    than `within` cells apart."""
    here, there = single_piece(observation), single_piece(goal)
    if here is None or there is None:
        return None
    cell_px = math.sqrt(cell_area_px(observation.shape[0]))
    offset = math.dist(here.centroid, there.centroid) / cell_px
    if offset > within:
        return None
    ious = turn_ious(here, there)
    candidates = TURNS[ious >= ious.max() - IOU_SLACK]
    return TurnReading(float(candidates[np.argmin(np.abs(candidates))]), offset, radius(here) / cell_px)


def radius(piece: Piece) -> float:
    """Pixels from the piece's centre to its farthest pixel."""
    rows, cols = np.nonzero(piece.mask)
    return float(np.hypot(rows - piece.centroid[0], cols - piece.centroid[1]).max())


def with_turn(action: np.ndarray, turn: float, bound: float) -> np.ndarray:
    """The action with both torques (its last two components) asking for `turn`: at the bound for a turn
    of a step or more, in proportion below."""
    torque = float(np.clip(turn / TURN_PER_STEP_RAD, -1.0, 1.0)) * bound
    out = np.asarray(action, np.float32).copy()
    out[2:] = torque
    return out


def goal_turn(bound: float) -> GoalTurn:
    return GoalTurn(measure=turn_to_goal, apply=lambda action, turn: with_turn(action, turn, bound))
