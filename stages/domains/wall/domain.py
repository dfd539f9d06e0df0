"""Block-wall simulation: a green cube pushed around a table past a red wall, seen from straight above."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from stages.domains.base import PlanScores, TaskLabels
from stages.domains.block_scene import BlockScene
from stages.domains.json_fields import read_pair
from stages.domains.wall.geometry import (
    CONTEXT_HIGH,
    CONTEXT_LOW,
    FACE_GAP,
    INFLATED_HALF,
    MAX_TRIES,
    STATE_LIMIT,
    TABLE_HALF,
    WALL_HALF,
    overlaps,
)
from stages.domains.wall.scene import _XML
from stages.domains.wall.scores import score_plan
from stages.domains.wall.spec import SPEC
from stages.domains.wall.tasks import is_blocked, sample_task


class WallDomain(BlockScene):
    """A kinematic cube that slides along, and never through, an axis-aligned wall."""

    spec = SPEC
    table_half = TABLE_HALF
    state_limit = STATE_LIMIT
    max_tries = MAX_TRIES

    def __init__(self) -> None:
        super().__init__(_XML, ["wall"])
        self._context = np.zeros(2, np.float32)
        self._state = np.array([-0.5, 0.0], np.float32)
        self._sync()

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(CONTEXT_LOW, CONTEXT_HIGH).astype(np.float32)

    def sample_test_task(
        self, rng: np.random.Generator, index: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Even-numbered test tasks have the straight line blocked by the wall."""
        return sample_task(self, rng, blocked=index % 2 == 0)

    def task_labels(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
        return {"blocked": is_blocked(context, start, goal)}

    def context_warnings(self, context: np.ndarray) -> list[str]:
        return []

    def overlaps(self, context: np.ndarray, state: np.ndarray) -> bool:
        return bool(overlaps(context, state))

    def obstacle_words(self, context: np.ndarray) -> str:
        return f"the wall at {np.asarray(context).tolist()}"

    def state_bound(self) -> float:
        return float(np.float32(STATE_LIMIT))

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        return score_plan(plan, context_image, goal_image)

    def reset(self, context: np.ndarray, state: np.ndarray) -> None:
        """Place the wall and the block; raises ValueError when the block position is invalid."""
        error = self.validate_state(context, state)
        if error is not None:
            raise ValueError(error)
        self._context = np.asarray(context, np.float32).copy()
        self._state = np.asarray(state, np.float32).copy()
        self._sync()

    def step(self, action: np.ndarray) -> np.ndarray:
        move = np.clip(np.asarray(action, np.float64), -self.spec.action_bound, self.spec.action_bound)
        position = self._state.copy()
        for axis in range(2):
            position[axis] = self._move_along(position, axis, float(move[axis]))
        self._state = position
        self._sync()
        return self._state.copy()

    def _move_along(self, position: np.ndarray, axis: int, move: float) -> np.float32:
        """The new coordinate along ``axis``, stopped at the wall face instead of entering the wall."""
        old = position[axis]
        target = position.copy()
        target[axis] = np.float32(np.clip(float(old) + move, -STATE_LIMIT, STATE_LIMIT))
        if not overlaps(self._context, target):
            return target[axis]
        side = -1.0 if move > 0.0 else 1.0
        face = float(self._context[axis]) + side * (INFLATED_HALF[axis] + FACE_GAP)
        target[axis] = np.float32(face)
        if abs(face) > STATE_LIMIT or overlaps(self._context, target):
            return old
        return target[axis]

    def _sync(self) -> None:
        self.data.mocap_pos[0, :2] = self._context
        self.data.qpos[self._block_qpos] = self._state
        mujoco.mj_forward(self.model, self.data)

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]:
        return {"wall_xy": [float(value) for value in context]}

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        context = read_pair(data, "wall_xy")
        if np.any(np.abs(context) > (TABLE_HALF - WALL_HALF).astype(np.float32)):
            raise ValueError(f"'wall_xy' {context.tolist()} puts the wall off the table")
        return context
