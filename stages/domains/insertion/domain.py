"""Block insertion: a blue polyomino, never seen in training, pushed and turned through a wall's opening.

The context is the agent's own shape. As a vector it is ``[n, x0, y0, x1, y1, ...]`` padded with zeros to
``1 + 2 * MAX_CELLS`` numbers; as a picture it is the shape rendered at a random pose (the same rule for
training data and for test tasks, where the pose is drawn from a seed derived from the task itself). The
state is the pose (x, y, yaw) of the shape's centroid.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np

from stages.domains.base import PlanScores, TaskLabels
from stages.domains.insertion import exploration
from stages.domains.insertion.exploration import DEFAULT, Exploration
from stages.domains.insertion.geometry import TABLE_HALF, cell_centres, on_table, overlaps_wall, side_of_wall
from stages.domains.insertion.scene import Scene
from stages.domains.insertion.scores import completeness, feasibility, fidelity
from stages.domains.insertion.shapes import (
    TEST_CELL_COUNTS,
    TRAIN_CELL_COUNTS,
    sample_shape,
    shape_problem,
    symmetries,
)
from stages.domains.insertion.spec import CONTEXT_DIM, SPEC
from stages.domains.json_fields import read_numbers

MAX_TRIES = 10_000
MIN_EASY_DISTANCE = 0.2
"""Least mean per-cell distance between start and goal of an easy task (twice the success threshold)."""


def encode_shape(cells: np.ndarray) -> np.ndarray:
    context = np.zeros(CONTEXT_DIM, np.float32)
    context[0] = len(cells)
    context[1 : 1 + 2 * len(cells)] = np.asarray(cells).reshape(-1)
    return context


def decode_shape(context: np.ndarray) -> np.ndarray:
    n = int(round(float(context[0])))
    return np.rint(np.asarray(context[1 : 1 + 2 * n], np.float64)).astype(np.int64).reshape(n, 2)


def mean_cell_distance(
    cells: np.ndarray, pose: np.ndarray, goal: np.ndarray, matches: list[np.ndarray] | None = None
) -> float:
    """Mean over cells of the distance between each cell's centre at `pose` and at `goal`.

    Cells are matched through the shape's own quarter-turn symmetries (`matches`, computed when not
    given; a picture cannot tell them apart), taking the closest match.
    """
    here, there = cell_centres(cells, pose), cell_centres(cells, goal)
    return min(
        float(np.mean(np.linalg.norm(here - there[permutation], axis=1)))
        for permutation in (symmetries(cells) if matches is None else matches)
    )


def _seed_of(*arrays: np.ndarray) -> int:
    digest = hashlib.sha256(b"".join(np.asarray(a, np.float32).tobytes() for a in arrays)).digest()
    return int.from_bytes(digest[:8], "little")


def _pose(data: Any, key: str) -> np.ndarray:
    return read_numbers(data, key, 3, "[x, y, yaw]")


def _cells(data: Any) -> np.ndarray:
    if not isinstance(data, dict) or "cells" not in data:
        raise ValueError("missing key 'cells'")
    value = data["cells"]
    pairs = value if isinstance(value, list) else None
    if pairs is None or not all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(v, int) and not isinstance(v, bool) for v in p)
        for p in pairs
    ):
        raise ValueError(f"'cells' must be a list of [x, y] integer pairs, got {value!r}")
    cells = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    problem = shape_problem(cells)
    if problem is not None:
        raise ValueError(problem)
    return cells


class InsertionDomain:
    """A rigid polyomino on a 0.8 x 0.8 table, with a fixed wall whose opening it must be turned to pass."""

    spec = SPEC
    metres_per_pixel = 2 * TABLE_HALF / SPEC.image_size

    def __init__(self) -> None:
        self.scene = Scene(SPEC.image_size)
        self.cells = np.zeros((1, 2), np.int64)
        self._matches = symmetries(self.cells)
        self._context = encode_shape(self.cells)
        self._state = np.zeros(3, np.float32)
        self.exploration: Exploration = DEFAULT
        """The exploration of collected trajectories (start poses and actions)."""

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        return encode_shape(sample_shape(int(rng.choice(TRAIN_CELL_COUNTS)), rng))

    def sample_test_context(self, n_cells: int, rng: np.random.Generator) -> np.ndarray:
        if n_cells not in TEST_CELL_COUNTS:
            raise ValueError(f"test shapes have {', '.join(map(str, TEST_CELL_COUNTS))} cells, not {n_cells}")
        return encode_shape(sample_shape(n_cells, rng))

    def sample_pose(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A uniformly random pose on the table, clear of the wall."""
        cells = decode_shape(context)
        for _ in range(MAX_TRIES):
            xy = rng.uniform(-TABLE_HALF, TABLE_HALF, size=2)
            pose = np.array([*xy, rng.uniform(-np.pi, np.pi)], np.float32)
            if on_table(cells, pose) and not overlaps_wall(cells, pose):
                return pose
        raise RuntimeError(f"no free pose found for the {len(cells)}-cell shape")

    def sample_pose_on_side(self, context: np.ndarray, side: int, rng: np.random.Generator) -> np.ndarray:
        cells = decode_shape(context)
        for _ in range(MAX_TRIES):
            pose = self.sample_pose(context, rng)
            if side_of_wall(cells, pose) == side:
                return pose
        raise RuntimeError(f"no pose found for the {len(cells)}-cell shape on side {side} of the wall")

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Where a training trajectory starts: lined up in front of the opening (a share
        `exploration.aligned_starts` of them), else anywhere."""
        policy = self.exploration
        if rng.random() < policy.aligned_starts:
            cells = decode_shape(context)
            for _ in range(100):
                pose = exploration.aligned_start(cells, policy.aligned_yaw_noise, policy.aligned_y_noise, rng)
                if pose is not None:
                    return pose
        return self.sample_pose(context, rng)

    def sample_actions(self, rng: np.random.Generator, length: int) -> np.ndarray:
        """The random actions of a trajectory from the current pose: a shape that fits through the opening
        as it stands is pushed towards the far side (random strength, weaker turns), others get uniform
        random actions (see `exploration`)."""
        policy = self.exploration
        actions = exploration.actions(
            length, SPEC.action_bound, SPEC.action_dim, policy.hold_mean, rng, policy.turn_hold_mean
        )
        if policy.aligned_push and exploration.fits_opening(self.cells, self._state):
            actions = exploration.towards_far_side(actions, float(self._state[0]), SPEC.action_bound, rng)
        return actions

    def sample_test_task(
        self, rng: np.random.Generator, index: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Even indices are hard, odd ones easy; cell counts cycle through 3, 6, 11 within each kind."""
        n_cells = TEST_CELL_COUNTS[(index // 2) % len(TEST_CELL_COUNTS)]
        return self.sample_task(rng, blocked=index % 2 == 0, n_cells=n_cells)

    def sample_task(
        self, rng: np.random.Generator, blocked: bool, n_cells: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A test shape (3, 6 or 11 cells), start and goal on opposite sides (`blocked`: hard) or the same."""
        n = int(rng.choice(TEST_CELL_COUNTS)) if n_cells is None else n_cells
        context = self.sample_test_context(n, rng)
        cells = decode_shape(context)
        for _ in range(MAX_TRIES):
            side = int(rng.choice([-1, 1]))
            start = self.sample_pose_on_side(context, side, rng)
            goal = self.sample_pose_on_side(context, -side if blocked else side, rng)
            if blocked or mean_cell_distance(cells, start, goal) >= MIN_EASY_DISTANCE:
                return context, start, goal
        raise RuntimeError(f"no {'hard' if blocked else 'easy'} task found in {MAX_TRIES} tries")

    def task_labels(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
        """`difficulty`: hard when start and goal lie on opposite sides of the wall, else easy; `cells`."""
        hard = self.is_blocked(context, start, goal)
        return {"difficulty": "hard" if hard else "easy", "cells": str(len(decode_shape(context)))}

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        return PlanScores(
            fidelity=fidelity(plan, context_image),
            feasibility=feasibility(plan, context_image),
            completeness=completeness(plan, goal_image, context_image),
        )

    def context_warnings(self, context: np.ndarray) -> list[str]:
        n = len(decode_shape(context))
        if n < min(TEST_CELL_COUNTS):
            return [f"the shape has {n} cells; shapes of 3 to 11 cells are what this domain is built for"]
        return []

    def is_blocked(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
        """Start and goal on opposite sides of the wall: the shape must pass the opening (a hard task)."""
        cells = decode_shape(context)
        return side_of_wall(cells, start) * side_of_wall(cells, goal) == -1

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """Why the pose is impossible for the shape (off the table, or overlapping the wall), else None."""
        pose = np.asarray(state, np.float64)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            return f"a pose must be 3 finite numbers [x, y, yaw], got {pose.tolist()}"
        cells = decode_shape(context)
        if not on_table(cells, pose):
            return f"the shape at pose {pose.tolist()} leaves the table [-{TABLE_HALF:g}, {TABLE_HALF:g}]^2"
        if overlaps_wall(cells, pose):
            return f"the shape at pose {pose.tolist()} overlaps the wall"
        return None

    def reset(self, context: np.ndarray, state: np.ndarray) -> None:
        """Lay out the shape and place it; raises ValueError when the pose is invalid."""
        error = self.validate_state(context, state)
        if error is not None:
            raise ValueError(error)
        if not np.array_equal(np.asarray(context, np.float32), self._context):
            self._context = np.asarray(context, np.float32).copy()
            self.cells = decode_shape(self._context)
            self._matches = symmetries(self.cells)
            self.scene.set_shape(self.cells)
        self._state = np.asarray(state, np.float32).copy()
        self.scene.set_pose(self._state)

    def step(self, action: np.ndarray) -> np.ndarray:
        move = np.clip(np.asarray(action, np.float64), -SPEC.action_bound, SPEC.action_bound)
        self.scene.step(move, middle=len(self.cells) // 2)
        self._state = self.scene.pose()
        return self._state.copy()

    def render(self) -> np.ndarray:
        return self.scene.render()

    def render_context(self) -> np.ndarray:
        """The shape at a random pose, seeded by the shape and the current pose; the scene is kept."""
        rng = np.random.default_rng(_seed_of(self._context, self._state))
        here = self._state.copy()
        self.scene.set_pose(self.sample_state(self._context, rng))
        image = self.render()
        self.scene.set_pose(here)
        return image

    def penetration(self) -> float:
        return self.scene.penetration()

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        """Mean per-cell distance (see `mean_cell_distance`) for the shape last reset."""
        return mean_cell_distance(self.cells, state, goal, self._matches)

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Float (row, col) image coordinates, pixel centres at integers, of world points (..., 2)."""
        xy = np.asarray(xy, np.float64)
        row = (TABLE_HALF - xy[..., 1]) / self.metres_per_pixel - 0.5
        col = (xy[..., 0] + TABLE_HALF) / self.metres_per_pixel - 0.5
        return np.stack([row, col], axis=-1)

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]:
        return {"cells": decode_shape(context).tolist()}

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return encode_shape(_cells(data))

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]:
        return {"pose": [float(value) for value in state]}

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return _pose(data, "pose")

    def close(self) -> None:
        self.scene.close()
