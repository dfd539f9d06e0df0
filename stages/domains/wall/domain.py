"""Block-wall simulation: a green cube pushed around a table past a red wall, seen from straight above."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from stages.domains.base import PlanScores, TaskLabels
from stages.domains.json_fields import read_pair
from stages.domains.mujoco_scene import AGENT_GROUP, CameraRenderer, table_pixel, view_option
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


class WallDomain:
    """A kinematic cube that slides along, and never through, an axis-aligned wall."""

    spec = SPEC
    metres_per_pixel = 2 * TABLE_HALF / SPEC.image_size

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(_XML)
        self.data = mujoco.MjData(self.model)
        self._block_geom = self.model.geom("block").id
        self._wall_geom = self.model.geom("wall").id
        self._block_qpos = [self.model.joint(axis).qposadr[0] for axis in ("x", "y")]
        self._view = CameraRenderer(self.model, "top", SPEC.image_size)
        self._with_block = view_option()
        self._without_block = view_option(hide_groups=[AGENT_GROUP])
        self._context = np.zeros(2, np.float32)
        self._state = np.array([-0.5, 0.0], np.float32)
        self._sync()

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(CONTEXT_LOW, CONTEXT_HIGH).astype(np.float32)

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for _ in range(MAX_TRIES):
            state = rng.uniform(-STATE_LIMIT, STATE_LIMIT, size=2).astype(np.float32)
            if not overlaps(context, state):
                return state
        raise RuntimeError(f"no free state found next to wall at {context.tolist()}")

    def sample_actions(self, rng: np.random.Generator, length: int) -> np.ndarray:
        """Independent uniform displacements, one per step."""
        bound = self.spec.action_bound
        return rng.uniform(-bound, bound, size=(length, 2)).astype(np.float32)

    def sample_test_task(
        self, rng: np.random.Generator, index: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Even-numbered test tasks have the straight line blocked by the wall."""
        return sample_task(self, rng, blocked=index % 2 == 0)

    def task_labels(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
        return {"blocked": is_blocked(context, start, goal)}

    def context_warnings(self, context: np.ndarray) -> list[str]:
        return []

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        return score_plan(plan, context_image, goal_image)

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """An error message when ``state`` is off the table range or overlaps the wall, else None."""
        state = np.asarray(state, np.float64)
        if state.shape != (2,) or not np.all(np.isfinite(state)):
            return f"block position must be 2 finite numbers, got {state.tolist()}"
        if np.any(np.abs(state) > np.float32(STATE_LIMIT)):
            return f"block position {state.tolist()} is outside [-{STATE_LIMIT:g}, {STATE_LIMIT:g}]^2"
        if overlaps(context, state):
            return f"block at {state.tolist()} overlaps the wall at {np.asarray(context).tolist()}"
        return None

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

    def penetration(self) -> float:
        """Deepest block-wall penetration found by MuJoCo's collision detection (0.0 when apart)."""
        mujoco.mj_forward(self.model, self.data)
        pair = {self._block_geom, self._wall_geom}
        depths = [
            -float(contact.dist)
            for contact in self.data.contact[: self.data.ncon]
            if {int(contact.geom1), int(contact.geom2)} == pair
        ]
        return max([0.0, *depths])

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Float (row, col) image coordinates, pixel centres at integers, of world points (..., 2)."""
        return table_pixel(xy, TABLE_HALF, self.metres_per_pixel)

    def render(self) -> np.ndarray:
        return self._view.render(self.data, self._with_block)

    def render_context(self) -> np.ndarray:
        return self._view.render(self.data, self._without_block)

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        gap = np.asarray(state, np.float64) - np.asarray(goal, np.float64)
        return float(np.hypot(gap[0], gap[1]))

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]:
        return {"wall_xy": [float(value) for value in context]}

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        context = read_pair(data, "wall_xy")
        if np.any(np.abs(context) > (TABLE_HALF - WALL_HALF).astype(np.float32)):
            raise ValueError(f"'wall_xy' {context.tolist()} puts the wall off the table")
        return context

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]:
        return {"block_xy": [float(value) for value in state]}

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return read_pair(data, "block_xy")

    def close(self) -> None:
        self._view.close()
