"""What the block-wall and obstacle simulators share: a kinematic green block (slide joints `x`, `y`) on a
table seen from straight above by the camera `top`, and an obstacle of one or more geoms it never enters."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from stages.domains.base import DomainSpec
from stages.domains.json_fields import read_pair
from stages.domains.mujoco_scene import AGENT_GROUP, CameraRenderer, table_pixel, view_option


class BlockScene:
    spec: DomainSpec
    table_half: float
    state_limit: float
    """The block's centre stays within [-state_limit, state_limit]^2."""
    max_tries: int
    """Draws of a free block position before giving up."""

    def __init__(self, xml: str, obstacle_geoms: list[str]) -> None:
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self._block_geom = self.model.geom("block").id
        self._obstacle_geoms = {self.model.geom(name).id for name in obstacle_geoms}
        self._block_qpos = [self.model.joint(axis).qposadr[0] for axis in ("x", "y")]
        self._view = CameraRenderer(self.model, "top", self.spec.image_size)
        self._with_block = view_option()
        self._without_block = view_option(hide_groups=[AGENT_GROUP])

    @property
    def metres_per_pixel(self) -> float:
        return 2 * self.table_half / self.spec.image_size

    def overlaps(self, context: np.ndarray, state: np.ndarray) -> bool:
        """Whether a block centred at `state` overlaps the obstacle of `context`."""
        raise NotImplementedError

    def obstacle_words(self, context: np.ndarray) -> str:
        """How messages name the obstacle of `context`."""
        raise NotImplementedError

    def shown(self, state: np.ndarray) -> list[float]:
        """A block position as messages show it."""
        return np.asarray(state).tolist()

    def state_bound(self) -> float:
        """The largest coordinate `validate_state` accepts (the limit, give or take rounding)."""
        return self.state_limit

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        for _ in range(self.max_tries):
            state = rng.uniform(-self.state_limit, self.state_limit, size=2).astype(np.float32)
            if not self.overlaps(context, state):
                return state
        raise RuntimeError(f"no free state found next to {self.obstacle_words(context)}")

    def sample_actions(self, rng: np.random.Generator, length: int) -> np.ndarray:
        """Independent uniform displacements, one per step."""
        bound = self.spec.action_bound
        return rng.uniform(-bound, bound, size=(length, 2)).astype(np.float32)

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """An error message when `state` is off the table range or overlaps the obstacle, else None."""
        state = np.asarray(state, np.float64)
        if state.shape != (2,) or not np.all(np.isfinite(state)):
            return f"block position must be 2 finite numbers, got {state.tolist()}"
        if np.any(np.abs(state) > self.state_bound()):
            limit = self.state_limit
            return f"block position {self.shown(state)} is outside [-{limit:g}, {limit:g}]^2"
        if self.overlaps(context, state):
            return f"block at {self.shown(state)} overlaps {self.obstacle_words(context)}"
        return None

    def penetration(self) -> float:
        """Deepest block-obstacle penetration found by MuJoCo's collision detection (0.0 when apart)."""
        mujoco.mj_forward(self.model, self.data)
        depths = [
            -float(contact.dist)
            for contact in self.data.contact[: self.data.ncon]
            if self._block_geom in (contact.geom1, contact.geom2)
            and ({int(contact.geom1), int(contact.geom2)} - {self._block_geom}) <= self._obstacle_geoms
        ]
        return max([0.0, *depths])

    def world_to_pixel(self, xy: np.ndarray) -> np.ndarray:
        """Float (row, col) image coordinates, pixel centres at integers, of world points (..., 2)."""
        return table_pixel(xy, self.table_half, self.metres_per_pixel)

    def render(self) -> np.ndarray:
        return self._view.render(self.data, self._with_block)

    def render_context(self) -> np.ndarray:
        return self._view.render(self.data, self._without_block)

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float:
        gap = np.asarray(state, np.float64) - np.asarray(goal, np.float64)
        return float(np.hypot(gap[0], gap[1]))

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]:
        return {"block_xy": [float(value) for value in state]}

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray:
        return read_pair(data, "block_xy")

    def close(self) -> None:
        self._view.close()
