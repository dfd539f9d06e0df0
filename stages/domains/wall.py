"""Block-wall domain: a green cube pushed around a table past a red wall, seen from straight above."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

TABLE_HALF = 0.8
BLOCK_HALF = 0.12
WALL_HALF = np.array([0.06, 0.3])
STATE_LIMIT = TABLE_HALF - BLOCK_HALF
CONTEXT_LOW = np.array([-0.5, -0.26])
CONTEXT_HIGH = np.array([0.5, 0.26])
INFLATED_HALF = WALL_HALF + BLOCK_HALF
FACE_GAP = 1e-6
"""Distance kept between the block and a wall face it is stopped at, so float32 rounding cannot enter it."""
MAX_TRIES = 10_000

_XML = f"""
<mujoco model="wall">
  <visual>
    <quality offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.65 0.65 0.65" specular="0 0 0"/>
  </visual>
  <asset>
    <material name="table" rgba="0.85 0.85 0.85 1" specular="0" shininess="0" reflectance="0"/>
    <material name="block" rgba="0 0.8 0 1" specular="0" shininess="0" reflectance="0"/>
    <material name="wall" rgba="0.8 0 0 1" specular="0" shininess="0" reflectance="0"/>
  </asset>
  <worldbody>
    <camera name="top" pos="0 0 2" mode="fixed" projection="orthographic" fovy="{2 * TABLE_HALF}"/>
    <geom name="table" type="box" size="{TABLE_HALF} {TABLE_HALF} 0.01" pos="0 0 -0.01"
          material="table" contype="0" conaffinity="0" group="0"/>
    <body name="wall" mocap="true" pos="0 0 {BLOCK_HALF}">
      <geom name="wall" type="box" size="{WALL_HALF[0]} {WALL_HALF[1]} {BLOCK_HALF}" material="wall"
            contype="1" conaffinity="1" margin="0" group="0"/>
    </body>
    <body name="block" pos="0 0 {BLOCK_HALF}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <geom name="block" type="box" size="{BLOCK_HALF} {BLOCK_HALF} {BLOCK_HALF}" material="block"
            contype="1" conaffinity="1" margin="0" group="1"/>
    </body>
  </worldbody>
</mujoco>
"""


def overlaps(context: np.ndarray, state: np.ndarray) -> bool:
    """Whether the block at ``state`` overlaps the wall centred at ``context`` (open boxes)."""
    gap = np.abs(np.asarray(state, np.float64) - np.asarray(context, np.float64))
    return bool(np.all(gap < INFLATED_HALF))


def segment_hits_box(start: np.ndarray, end: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    """Whether the segment from ``start`` to ``end`` passes through the open axis-aligned box."""
    low, high = 0.0, 1.0
    delta = end - start
    for axis in range(2):
        lo_face = centre[axis] - half[axis] - start[axis]
        hi_face = centre[axis] + half[axis] - start[axis]
        if delta[axis] == 0.0:
            if not lo_face < 0.0 < hi_face:
                return False
            continue
        t0, t1 = sorted((lo_face / delta[axis], hi_face / delta[axis]))
        low, high = max(low, t0), min(high, t1)
    return low < high


def _pair(data: dict[str, Any], key: str) -> np.ndarray:
    if not isinstance(data, dict) or key not in data:
        raise ValueError(f"missing key {key!r}")
    value = data[key]
    try:
        pair = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{key!r} must be a list of 2 numbers, got {value!r}") from error
    if pair.shape != (2,) or not np.all(np.isfinite(pair)):
        raise ValueError(f"{key!r} must be a list of 2 finite numbers, got {value!r}")
    return pair.astype(np.float32)


class WallDomain:
    """A kinematic cube that slides along, and never through, an axis-aligned wall."""

    name = "wall"
    action_dim = 2
    action_bound = 0.05
    context_dim = 2
    state_dim = 2
    image_size = 64
    success_threshold = 0.24
    max_steps = 500
    replan_every = 200
    metres_per_pixel = 2 * TABLE_HALF / image_size

    def __init__(self) -> None:
        self.model = mujoco.MjModel.from_xml_string(_XML)
        self.data = mujoco.MjData(self.model)
        self._block_geom = self.model.geom("block").id
        self._wall_geom = self.model.geom("wall").id
        self._block_qpos = [self.model.joint(axis).qposadr[0] for axis in ("x", "y")]
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = self.model.camera("top").id
        self._with_block = mujoco.MjvOption()
        self._without_block = mujoco.MjvOption()
        self._without_block.geomgroup[1] = 0
        self._renderer: mujoco.Renderer | None = None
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

    def sample_action(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(-self.action_bound, self.action_bound, size=2).astype(np.float32)

    def sample_task(
        self, rng: np.random.Generator, blocked: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        accept = self.is_blocked if blocked else self._is_open_task
        for _ in range(MAX_TRIES):
            context = self.sample_context(rng)
            start = self.sample_state(context, rng)
            goal = self.sample_state(context, rng)
            if accept(context, start, goal):
                return context, start, goal
        raise RuntimeError(f"no {'blocked' if blocked else 'open'} task found in {MAX_TRIES} tries")

    def is_blocked(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
        """Start and goal on opposite sides of the wall, with the straight line between them through it."""
        opposite = (start[0] - context[0]) * (goal[0] - context[0]) < 0.0
        return (
            opposite
            and self.distance(start, goal) >= 0.5
            and segment_hits_box(
                start.astype(np.float64), goal.astype(np.float64), context.astype(np.float64), INFLATED_HALF
            )
        )

    def _is_open_task(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
        return self.distance(start, goal) >= 0.3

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
        move = np.clip(np.asarray(action, np.float64), -self.action_bound, self.action_bound)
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
        xy = np.asarray(xy, np.float64)
        row = (TABLE_HALF - xy[..., 1]) / self.metres_per_pixel - 0.5
        col = (xy[..., 0] + TABLE_HALF) / self.metres_per_pixel - 0.5
        return np.stack([row, col], axis=-1)

    def render(self) -> np.ndarray:
        return self._render(self._with_block)

    def render_context(self) -> np.ndarray:
        return self._render(self._without_block)

    def _render(self, option: mujoco.MjvOption) -> np.ndarray:
        renderer = self._get_renderer()
        renderer.update_scene(self.data, self._camera, option)
        return renderer.render()

    def _get_renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.image_size, self.image_size)
            for flag in (
                mujoco.mjtRndFlag.mjRND_SHADOW,
                mujoco.mjtRndFlag.mjRND_REFLECTION,
                mujoco.mjtRndFlag.mjRND_SKYBOX,
            ):
                self._renderer.scene.flags[flag] = False
        return self._renderer

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        gap = np.asarray(state, np.float64) - np.asarray(goal, np.float64)
        return float(np.hypot(gap[0], gap[1]))

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]:
        return {"wall_xy": [float(value) for value in context]}

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray:
        context = _pair(data, "wall_xy")
        if np.any(np.abs(context) > (TABLE_HALF - WALL_HALF).astype(np.float32)):
            raise ValueError(f"'wall_xy' {context.tolist()} puts the wall off the table")
        return context

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]:
        return {"block_xy": [float(value) for value in state]}

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return _pair(data, "block_xy")

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
