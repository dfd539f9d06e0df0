"""How training trajectories explore: where they start and which random actions they take.

Uniform starts with independent uniform actions (almost) never carry a shape through the opening: it
jitters in place and is rarely lined up with it. The exploration used for data starts half of the
trajectories in front of the opening with the shape's narrow side across it and pushes those towards the
far side with random strength (the other half start anywhere, with uniform actions);
docs/experiments/2026-12-13-insertion-exploration.md measures what each part changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stages.domains.insertion.geometry import (
    OPENING,
    TABLE_HALF,
    WALL_HALF_THICKNESS,
    cell_corners,
    on_table,
    overlaps_wall,
    side_of_wall,
)
from stages.domains.insertion.shapes import MAX_WIDTH_CELLS, centred

MAX_TRIES = 10_000


@dataclass(frozen=True)
class Exploration:
    hold_mean: float = 1.0
    """Mean number of steps an action is kept (geometric); 1 draws a new action every step."""
    turn_hold_mean: float = 1.0
    """Mean number of steps the two torques are kept (geometric), apart from the force: torques drawn anew
    every step mostly cancel, so the shape hardly turns and the inverse model never learns to turn it."""
    aligned_starts: float = 0.5
    """Share of trajectories that start lined up in front of the opening."""
    aligned_yaw_noise: float = 0.05
    """Standard deviation (rad) of the yaw of aligned starts around the passing orientation."""
    aligned_y_noise: float = 0.01
    """Standard deviation of the offset across the opening of aligned starts (the play is 0.04)."""
    aligned_push: bool = True
    """Aligned trajectories push towards the far side (random strength) and turn a third as hard."""


UNIFORM = Exploration(aligned_starts=0.0)
DEFAULT = Exploration(turn_hold_mean=4.0)


def passing_yaw(cells: np.ndarray) -> float:
    """A yaw (0 or pi/2) at which the shape's extent along the wall is at most MAX_WIDTH_CELLS."""
    span = centred(cells).max(axis=0) - centred(cells).min(axis=0) + 1
    return 0.0 if span[1] <= MAX_WIDTH_CELLS else np.pi / 2


def aligned_start(
    cells: np.ndarray, yaw_noise: float, y_noise: float, rng: np.random.Generator
) -> np.ndarray | None:
    """A pose in front of the opening on a random side, turned to pass; None when it would not fit."""
    yaw = passing_yaw(cells) + np.pi * rng.integers(2) + rng.normal(0.0, yaw_noise)
    corners = cell_corners(cells, np.array([0.0, 0.0, yaw]))
    xs, ys = corners[..., 0], corners[..., 1]
    side = 1 if rng.random() < 0.5 else -1
    near, far = (-xs.min(), xs.max()) if side > 0 else (xs.max(), -xs.min())
    room = TABLE_HALF - WALL_HALF_THICKNESS - near - far
    gap = rng.uniform(0.0, max(room, 0.0))
    x = side * (WALL_HALF_THICKNESS + gap) - (xs.min() if side > 0 else xs.max())
    pose = np.array([x, rng.normal(0, y_noise) - (ys.min() + ys.max()) / 2, yaw])
    if on_table(cells, pose) and not overlaps_wall(cells, pose):
        return pose.astype(np.float32)
    return None


def actions(
    n: int,
    bound: float,
    dim: int,
    hold_mean: float,
    rng: np.random.Generator,
    turn_hold_mean: float | None = None,
) -> np.ndarray:
    """`n` uniform random actions, each kept for a geometric number of steps of mean `hold_mean`; with a
    `turn_hold_mean` of its own, the torques (the components after the first two) are kept apart from the
    force for steps of that mean."""
    if turn_hold_mean is not None and turn_hold_mean != hold_mean:
        force = held_uniform(n, bound, 2, hold_mean, rng)
        return np.concatenate([force, held_uniform(n, bound, dim - 2, turn_hold_mean, rng)], axis=1)
    return held_uniform(n, bound, dim, hold_mean, rng)


def held_uniform(n: int, bound: float, dim: int, hold_mean: float, rng: np.random.Generator) -> np.ndarray:
    out = np.empty((n, dim), np.float32)
    current = rng.uniform(-bound, bound, size=dim)
    for t in range(n):
        if t == 0 or rng.random() < 1.0 / hold_mean:
            current = rng.uniform(-bound, bound, size=dim)
        out[t] = current
    return out


def fits_opening(cells: np.ndarray, pose: np.ndarray) -> bool:
    """Whether the shape, on one side of the wall, lies within the opening's band across it (so a straight
    push along x carries it through)."""
    ys = cell_corners(cells, pose)[..., 1]
    inside = ys.min() > -OPENING / 2 and ys.max() < OPENING / 2
    return bool(inside and side_of_wall(cells, pose) != 0)


def towards_far_side(
    actions: np.ndarray, start_x: float, bound: float, rng: np.random.Generator
) -> np.ndarray:
    """Random actions whose x-force points away from the start's side of the wall, with weaker torques."""
    out = actions.copy()
    out[:, 0] = -np.sign(start_x) * rng.uniform(0.0, bound, size=len(out))
    out[:, 2:] /= 3.0
    return out
