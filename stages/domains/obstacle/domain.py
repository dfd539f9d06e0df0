"""Obstacle simulation: a green block pushed around a red chain of three capsule links, seen from above."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from stages.domains.base import PlanScores, TaskLabels
from stages.domains.json_fields import read_pair
from stages.domains.mujoco_scene import AGENT_GROUP, CameraRenderer, table_pixel, view_option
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


class ObstacleDomain:
    """A kinematic square block that slides along, and never through, a chain of three capsules."""

    spec = SPEC
    metres_per_pixel = 2 * geo.TABLE_HALF / SPEC.image_size

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(_XML)
        self.data = mujoco.MjData(self.model)
        self._block_geom = self.model.geom("block").id
        self._link_geoms = [self.model.geom(f"link{i}").id for i in range(3)]
        self._link_mocaps = [int(self.model.body(f"link{i}").mocapid[0]) for i in range(3)]
        self._block_qpos = [self.model.joint(axis).qposadr[0] for axis in ("x", "y")]
        self._view = CameraRenderer(self.model, "top", SPEC.image_size)
        self._with_block = view_option()
        self._without_block = view_option(hide_groups=[AGENT_GROUP])
        self._context = DEFAULT_CONTEXT.copy()
        self._state = np.array([geo.STATE_LIMIT, geo.STATE_LIMIT], np.float32)
        self._place_links()
        mujoco.mj_forward(self.model, self.data)

    def sample_context(self, rng: np.random.Generator) -> np.ndarray:
        return geo.sample_context(rng)

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for _ in range(geo.MAX_TRIES):
            state = rng.uniform(-geo.STATE_LIMIT, geo.STATE_LIMIT, size=2).astype(np.float32)
            if not geo.overlaps(context, state):
                return state
        raise RuntimeError(f"no free state found next to the obstacle {context.tolist()}")

    def sample_actions(self, rng: np.random.Generator, length: int) -> np.ndarray:
        """Independent uniform displacements, one per step."""
        bound = self.spec.action_bound
        return rng.uniform(-bound, bound, size=(length, 2)).astype(np.float32)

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

    def plan_scores(self, plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
        return score_plan(plan, context_image, goal_image)

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """An error message when ``state`` is off the table or overlaps the obstacle, else None."""
        state = np.asarray(state, np.float64)
        if state.shape != (2,) or not np.all(np.isfinite(state)):
            return f"block position must be 2 finite numbers, got {state.tolist()}"
        if np.any(np.abs(state) > geo.STATE_LIMIT + EDGE_TOLERANCE):
            limit = geo.STATE_LIMIT
            return f"block position {np.round(state, 4).tolist()} is outside [-{limit:g}, {limit:g}]^2"
        if geo.overlaps(context, state):
            return f"block at {np.round(state, 4).tolist()} overlaps the obstacle"
        return None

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

    def penetration(self) -> float:
        """Deepest block-link penetration found by MuJoCo's collision detection (0.0 when apart)."""
        mujoco.mj_forward(self.model, self.data)
        links = set(self._link_geoms)
        depths = [
            -float(contact.dist)
            for contact in self.data.contact[: self.data.ncon]
            if self._block_geom in (contact.geom1, contact.geom2)
            and ({int(contact.geom1), int(contact.geom2)} - {self._block_geom}) <= links
        ]
        return max([0.0, *depths])

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Float (row, col) image coordinates, pixel centres at integers, of world points (..., 2)."""
        return table_pixel(xy, geo.TABLE_HALF, self.metres_per_pixel)

    def render(self) -> np.ndarray:
        return self._view.render(self.data, self._with_block)

    def render_context(self) -> np.ndarray:
        return self._view.render(self.data, self._without_block)

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        gap = np.asarray(state, np.float64) - np.asarray(goal, np.float64)
        return float(np.hypot(gap[0], gap[1]))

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

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]:
        return {"block_xy": [float(value) for value in state]}

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return read_pair(data, "block_xy")

    def close(self) -> None:
        self._view.close()
