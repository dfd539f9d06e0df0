"""Plane geometry of the arm scene: the workspace, the wall and the gripper's footprint."""

from __future__ import annotations

import numpy as np

from stages.domains.arm.scene import BLOCK_HALF, TABLE_CENTRE, WALL_CENTRE, WALL_HALF
from stages.domains.boxes import segment_hits_box

WORKSPACE_LOW = TABLE_CENTRE - np.array([0.38, 0.27])
WORKSPACE_HIGH = TABLE_CENTRE + np.array([0.38, 0.27])
"""Where the hand's centre (and a free block's centre) may be: 7-8 cm inside the table's edges."""
FOOTPRINT_HALF = np.array([0.075, 0.045])
"""Half extents of the box around the hand's centre that holds the finger pads and claws (+-0.063 x +-0.024)
and a carried block (+-0.03), with about 1 cm to spare for the hand's lag and twist and the block's tilt."""
HAND_KEEP_OUT_HALF = WALL_HALF + FOOTPRINT_HALF
"""The hand's centre stays outside this box around the wall centre."""
BLOCK_KEEP_OUT_HALF = WALL_HALF + BLOCK_HALF
FACE_GAP = 1e-6


def inside_box(point: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    """Whether ``point`` lies in the open axis-aligned box."""
    return bool(np.all(np.abs(np.asarray(point, np.float64) - centre) < half))


def in_workspace(point: np.ndarray) -> bool:
    point = np.asarray(point, np.float64)
    return bool(np.all(point >= WORKSPACE_LOW - 1e-9) and np.all(point <= WORKSPACE_HIGH + 1e-9))


def hand_blocked(point: np.ndarray) -> bool:
    """Whether the gripper centred at ``point`` would overlap the wall."""
    return inside_box(point, WALL_CENTRE, HAND_KEEP_OUT_HALF)


def block_blocked(point: np.ndarray) -> bool:
    """Whether a block centred at ``point`` would overlap the wall."""
    return inside_box(point, WALL_CENTRE, BLOCK_KEEP_OUT_HALF)


def slide(position: np.ndarray, move: np.ndarray) -> np.ndarray:
    """Where the hand's centre goes when asked to move by ``move``: axis by axis, clipped to the workspace
    and stopped at the face of the wall's keep-out box instead of entering it."""
    result = np.asarray(position, np.float64).copy()
    for axis in range(2):
        result[axis] = _slide_axis(result, axis, float(move[axis]))
    return result


def _slide_axis(position: np.ndarray, axis: int, move: float) -> float:
    old = float(position[axis])
    target = position.copy()
    target[axis] = np.clip(old + move, WORKSPACE_LOW[axis], WORKSPACE_HIGH[axis])
    if not hand_blocked(target):
        return float(target[axis])
    side = -1.0 if move > 0.0 else 1.0
    target[axis] = WALL_CENTRE[axis] + side * (HAND_KEEP_OUT_HALF[axis] + FACE_GAP)
    if not in_workspace(target) or hand_blocked(target):
        return old
    return float(target[axis])


def through_wall(start: np.ndarray, end: np.ndarray) -> bool:
    """Whether going straight from ``start`` to ``end`` passes through the wall itself."""
    return segment_hits_box(start, end, WALL_CENTRE, WALL_HALF)


def wall_side(point: np.ndarray) -> int:
    """+1 beyond the wall's line (far from the robot), -1 on the robot's side."""
    return 1 if float(point[1]) > WALL_CENTRE[1] else -1
