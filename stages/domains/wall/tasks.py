"""Block-wall tasks: blocked ones (the wall between start and goal) and open ones."""

from __future__ import annotations

import numpy as np

from stages.domains.base import Domain
from stages.domains.boxes import segment_hits_box
from stages.domains.wall.geometry import INFLATED_HALF, MAX_TRIES

MIN_BLOCKED_DISTANCE = 0.5
MIN_OPEN_DISTANCE = 0.3


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    gap = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    return float(np.hypot(gap[0], gap[1]))


def is_blocked(context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
    """Start and goal on opposite sides of the wall, with the straight line between them through it."""
    opposite = (start[0] - context[0]) * (goal[0] - context[0]) < 0.0
    return bool(
        opposite
        and _distance(start, goal) >= MIN_BLOCKED_DISTANCE
        and segment_hits_box(
            start.astype(np.float64), goal.astype(np.float64), context.astype(np.float64), INFLATED_HALF
        )
    )


def is_open_task(context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
    return _distance(start, goal) >= MIN_OPEN_DISTANCE


def sample_task(
    domain: Domain, rng: np.random.Generator, blocked: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A random context with a start and a goal, blocked or open as asked."""
    accept = is_blocked if blocked else is_open_task
    for _ in range(MAX_TRIES):
        context = domain.sample_context(rng)
        start = domain.sample_state(context, rng)
        goal = domain.sample_state(context, rng)
        if accept(context, start, goal):
            return context, start, goal
    raise RuntimeError(f"no {'blocked' if blocked else 'open'} task found in {MAX_TRIES} tries")
