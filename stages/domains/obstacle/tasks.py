"""Obstacle-domain tasks and their labels: whether the chain blocks the straight line, and which detour
the block needs.

Detours: `leave_pocket` (the start lies in a pocket of the chain), `enter_pocket` (the goal does),
`far_end` (heading straight for the goal runs into a pocket first: the block must go around the far end
of the concave shape), `around` (any other blocked task) and `none` (the straight line is free).
"""

from __future__ import annotations

import numpy as np

from stages.domains.base import Domain, TaskLabels
from stages.domains.obstacle.geometry import (
    MAX_TRIES,
    has_pocket,
    in_pocket_many,
    joints_of,
    overlaps_many,
)

MIN_TASK_DISTANCE = 1.0
"""Start and goal of a test task lie at least this far apart (more than the 0.75 success threshold)."""
LINE_SPACING = 0.01
TEST_KINDS = ("leave_pocket", "open", "blocked", "open", "far_end", "open", "blocked", "open")
"""What test task `index` is asked to be: TEST_KINDS[index % 8]; `blocked` accepts any blocked detour."""


def _line(start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    start, goal = np.asarray(start, np.float64), np.asarray(goal, np.float64)
    count = max(2, int(np.ceil(np.linalg.norm(goal - start) / LINE_SPACING)) + 1)
    t = np.linspace(0.0, 1.0, count)[:, None]
    return start + t * (goal - start)


def task_labels(context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
    line = _line(start, goal)
    hits = overlaps_many(line, context)
    if not hits.any():
        return {"blocked": False, "detour": "none"}
    pocket = in_pocket_many(line, context)
    if pocket[0]:
        detour = "leave_pocket"
    elif pocket[-1]:
        detour = "enter_pocket"
    elif pocket[: int(np.argmax(hits))].any():
        detour = "far_end"
    else:
        detour = "around"
    return {"blocked": True, "detour": detour}


def _accepts(kind: str, labels: TaskLabels) -> bool:
    if kind == "open":
        return not labels["blocked"]
    if kind == "blocked":
        return bool(labels["blocked"])
    return labels["detour"] == kind


def sample_pocket_state(context: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """A free block position inside a pocket of the chain, or None if none was found."""
    joints = joints_of(context)
    low, high = joints.min(axis=0), joints.max(axis=0)
    points = rng.uniform(low, high, size=(256, 2))
    inside = points[in_pocket_many(points, context)]
    return inside[0].astype(np.float32) if len(inside) else None


def sample_test_task(
    domain: Domain, rng: np.random.Generator, index: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Test task `index`, of the kind TEST_KINDS[index % 8]; start and goal MIN_TASK_DISTANCE apart."""
    kind = TEST_KINDS[index % len(TEST_KINDS)]
    for _ in range(MAX_TRIES):
        context = domain.sample_context(rng)
        if kind in ("leave_pocket", "far_end") and not has_pocket(context):
            continue
        in_pocket = kind == "leave_pocket"
        start = sample_pocket_state(context, rng) if in_pocket else domain.sample_state(context, rng)
        if start is None:
            continue
        for _ in range(50):
            goal = domain.sample_state(context, rng)
            if np.linalg.norm(goal - start) < MIN_TASK_DISTANCE:
                continue
            if _accepts(kind, task_labels(context, start, goal)):
                return context, start, goal
    raise RuntimeError(f"no {kind} obstacle task found in {MAX_TRIES} tries")
