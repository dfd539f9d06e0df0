"""Obstacle simulation: a green block pushed around a red chain of three capsule links, seen from above."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from stages.domains.base import PlanScores, TaskLabels
from stages.domains.block_scene import BlockScene
from stages.domains.json_fields import read_pair
from stages.domains.obstacle import geometry as geo
from stages.domains.obstacle.scene import _XML
from stages.domains.obstacle.scores import score_plan
from stages.domains.obstacle.spec import SPEC
from stages.domains.obstacle.tasks import sample_test_task, task_labels

_LIE_FLAT = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0])
"""Quarter turn about y: a capsule's axis (local z) onto x."""

DEFAULT_CONTEXT = geo.chain_from_shape(np.array([-0.4, -0.4]), 0.0, np.full(3, 0.8), np.array([90.0, 90.0]))
"""A U open to the left, shown until the first reset."""


EDGE_TOLERANCE = 1e-6
"""A block stopped at the table's edge may lie this far past it after float32 rounding."""


class ObstacleDomain(BlockScene):
    """A kinematic square block that slides along, and never through, a chain of three capsules."""

    spec = SPEC
    table_half = geo.TABLE_HALF
    state_limit = geo.STATE_LIMIT
    max_tries = geo.MAX_TRIES

    def __init__(self) -> None:
        links = [f"link{i}" for i in range(3)]
        super().__init__(_XML, links)
        self._link_geoms = [self.model.geom(name).id for name in links]
        self._link_mocaps = [int(self.model.body(name).mocapid[0]) for name in links]
        self._context = DEFAULT_CONTEXT.copy()
        self._state = np.array([geo.STATE_LIMIT, geo.STATE_LIMIT], np.float32)
        self._place_links()
        mujoco.mj_forward(self.model, self.data)

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        return geo.sample_context(rng)

    def sample_test_task(
        self, rng: np.random.Generator, index: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return sample_test_task(self, rng, index)

    def task_labels(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> TaskLabels:
        return task_labels(context, start, goal)

    def context_warnings(self, context: np.ndarray) -> list[str]:
        problems = geo.training_range_problems(context)
        if not problems:
            return []
        return [f"the obstacle is outside what was trained on: {'; '.join(problems)}"]

    def overlaps(self, context: np.ndarray, state: np.ndarray) -> bool:
        return bool(geo.overlaps(context, state))

    def obstacle_words(self, context: np.ndarray) -> str:
        return "the obstacle"

    def shown(self, state: np.ndarray) -> list[float]:
        return np.round(state, 4).tolist()

    def state_bound(self) -> float:
        return geo.STATE_LIMIT + EDGE_TOLERANCE

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        return score_plan(plan, context_image, goal_image)

    def reset(self, context: np.ndarray, state: np.ndarray) -> None:
        """Place the chain and the block; raises ValueError when the block position is invalid."""
        error = self.validate_state(context, state)
        if error is not None:
            raise ValueError(error)
        context = np.asarray(context, np.float32)
        if not np.array_equal(context, self._context):
            self._context = context.copy()
            self._place_links()
        self._state = np.asarray(state, np.float32).copy()
        self._sync()

    def step(self, action: np.ndarray) -> np.ndarray:
        bound = self.spec.action_bound
        move = np.clip(np.asarray(action, np.float64), -bound, bound)
        self._state = geo.move_block(self._context, self._state, move)
        self._sync()
        return self._state.copy()

    def _place_links(self) -> None:
        """Size and pose each capsule; its collision bounds (rbound, aabb) are resized with it."""
        starts, ends = geo.links_of(self._context)
        for geom, mocap, start, end in zip(self._link_geoms, self._link_mocaps, starts, ends, strict=True):
            half_length = max(float(np.linalg.norm(end - start)) / 2, 1e-6)
            heading = float(np.arctan2(end[1] - start[1], end[0] - start[0]))
            turn = np.array([np.cos(heading / 2), 0.0, 0.0, np.sin(heading / 2)])
            quat = np.zeros(4)
            mujoco.mju_mulQuat(quat, turn, _LIE_FLAT)
            self.model.geom_size[geom, :2] = (geo.LINK_RADIUS, half_length)
            self.model.geom_rbound[geom] = geo.LINK_RADIUS + half_length
            self.model.geom_aabb[geom, 3:] = (geo.LINK_RADIUS, geo.LINK_RADIUS, geo.LINK_RADIUS + half_length)
            self.data.mocap_pos[mocap] = (*(0.5 * (start + end)), geo.BLOCK_HALF)
            self.data.mocap_quat[mocap] = quat

    def _sync(self) -> None:
        """Body and geom poses for rendering (the fixed camera's pose was set once by mj_forward)."""
        self.data.qpos[self._block_qpos] = self._state
        mujoco.mj_kinematics(self.model, self.data)

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]:
        return {"joints_xy": [[float(x), float(y)] for x, y in geo.joints_of(context)]}

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        if not isinstance(data, dict) or "joints_xy" not in data:
            raise ValueError("missing key 'joints_xy' (a list of 4 [x, y] points, the ends of the 3 links)")
        points = data["joints_xy"]
        if not isinstance(points, list) or len(points) != 4:
            raise ValueError(f"'joints_xy' must be a list of 4 [x, y] points, got {points!r}")
        names = [f"joints_xy[{i}]" for i in range(4)]
        joints = np.stack([read_pair({name: p}, name) for name, p in zip(names, points, strict=True)])
        context = joints.reshape(-1).astype(np.float32)
        lengths = geo.link_lengths(context)
        if np.any(lengths < geo.MIN_LINK_LENGTH):
            short = int(np.argmin(lengths))
            raise ValueError(
                f"link {short} of 'joints_xy' is {lengths[short]:.3g} long, shorter than the capsule's "
                f"diameter {geo.MIN_LINK_LENGTH:g}"
            )
        reach = geo.TABLE_HALF - geo.LINK_RADIUS
        if np.any(np.abs(joints) > reach):
            raise ValueError(
                f"'joints_xy' puts the obstacle off the table (joints must lie in [-{reach:g}, {reach:g}]^2)"
            )
        return context
