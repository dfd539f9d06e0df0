"""The MuJoCo scene: a rigid polyomino sliding on the table, pushed against a fixed wall with one opening.

The shape is one body with a slide joint in x, one in y and a hinge about the vertical axis through its
centroid, and one box geom per cell (``MAX_CELLS`` of them; cells a shape does not use are hidden and do
not collide). Contacts with the wall and with the table's (invisible) rim are frictionless, so a pushed
shape slides along the wall and into the opening. The joints are damped: one action step pushes for
``PUSH_SECONDS`` and then lets the shape coast to rest for ``SETTLE_SECONDS``, after which the pose alone is
the state (the little velocity left is cleared).
"""

from __future__ import annotations

import mujoco
import numpy as np

from stages.domains.insertion.geometry import CELL, TABLE_HALF, WALL_SEGMENTS
from stages.domains.insertion.shapes import MAX_CELLS, centred
from stages.domains.mujoco_scene import RED, CameraRenderer, top_down_table_xml, view_option

TIMESTEP = 0.002
PUSH_SECONDS = 0.2
SETTLE_SECONDS = 0.1
FORCE_UPDATES = 4
"""Times per push the force is re-applied at the middle cell's current position."""
CELL_MASS = 0.0005
LINEAR_DAMPING = 0.25
"""N s/m: a full 0.05 N push moves the shape about 0.04 per step."""
ANGULAR_DAMPING = 0.25
"""N m s/rad: both torques at full 0.05 N m turn the shape about 0.08 rad per step."""
HIDDEN_GROUP = 3
RIM_HALF = 0.05
BLUE = "0.1 0.25 0.9 1"


def _cell_geoms() -> str:
    return "\n".join(
        f'<geom name="cell{i}" type="box" size="{CELL / 2} {CELL / 2} {CELL / 2}" material="shape" '
        f'contype="1" conaffinity="0" condim="1" margin="0"/>'
        for i in range(MAX_CELLS)
    )


def _wall_geoms() -> str:
    return "\n".join(
        f'<geom name="wall{i}" type="box" pos="{c[0]} {c[1]} {CELL / 2}" size="{h[0]} {h[1]} {CELL / 2}" '
        f'material="wall" contype="0" conaffinity="1" condim="1" margin="0"/>'
        for i, (c, h) in enumerate(WALL_SEGMENTS)
    )


def _rim_geoms() -> str:
    offset, length = TABLE_HALF + RIM_HALF, TABLE_HALF + 2 * RIM_HALF
    boxes = [(offset, 0.0, RIM_HALF, length), (-offset, 0.0, RIM_HALF, length)]
    boxes += [(0.0, offset, length, RIM_HALF), (0.0, -offset, length, RIM_HALF)]
    return "\n".join(
        f'<geom name="rim{i}" type="box" pos="{x} {y} {CELL / 2}" size="{hx} {hy} {CELL / 2}" '
        f'group="{HIDDEN_GROUP}" contype="0" conaffinity="1" condim="1" margin="0"/>'
        for i, (x, y, hx, hy) in enumerate(boxes)
    )


XML = top_down_table_xml(
    "insertion",
    TABLE_HALF,
    {"shape": BLUE, "wall": RED},
    f"""    {_wall_geoms()}
    {_rim_geoms()}
    <body name="shape" pos="0 0 {CELL / 2}">
      <joint name="x" type="slide" axis="1 0 0" damping="{LINEAR_DAMPING}"/>
      <joint name="y" type="slide" axis="0 1 0" damping="{LINEAR_DAMPING}"/>
      <joint name="yaw" type="hinge" axis="0 0 1" damping="{ANGULAR_DAMPING}"/>
      <inertial pos="0 0 0" mass="{CELL_MASS}" diaginertia="1e-6 1e-6 1e-6"/>
      {_cell_geoms()}
    </body>""",
    options=f"""  <option timestep="{TIMESTEP}" gravity="0 0 0" integrator="implicitfast">
    <flag midphase="disable"/>
  </option>
  <default>
    <geom solref="{2 * TIMESTEP} 1" solimp="0.99 0.999 0.0005"/>
  </default>
""",
)


class Scene:
    """One MuJoCo model whose shape body is re-laid for each new shape."""

    def __init__(self, image_size: int) -> None:
        self.model = mujoco.MjModel.from_xml_string(XML)
        self.data = mujoco.MjData(self.model)
        self._body = self.model.body("shape").id
        self._cell_ids = np.array([self.model.geom(f"cell{i}").id for i in range(MAX_CELLS)])
        self.model.geom_sameframe[self._cell_ids] = 0
        self._wall_ids = {self.model.geom(f"wall{i}").id for i in range(len(WALL_SEGMENTS))}
        self._view = CameraRenderer(self.model, "top", image_size)
        self._option = view_option(hide_groups=[HIDDEN_GROUP])
        self.offsets = np.zeros((1, 2))
        self.set_shape(np.zeros((1, 2), np.int64))

    def set_shape(self, cells: np.ndarray) -> None:
        """Lay the body's cells out as `cells` (grid offsets), with mass and inertia to match."""
        self.offsets = centred(cells) * CELL
        n = len(self.offsets)
        for i, geom in enumerate(self._cell_ids):
            used = i < n
            self.model.geom_pos[geom, :2] = self.offsets[i] if used else 0.0
            self.model.geom_contype[geom] = 1 if used else 0
            self.model.geom_group[geom] = 0 if used else HIDDEN_GROUP
        mass = CELL_MASS * n
        spin = CELL_MASS * float(np.sum(self.offsets**2) + n * CELL**2 / 6)
        self.model.body_mass[self._body] = mass
        self.model.body_inertia[self._body] = [spin / 2, spin / 2, spin]
        self.data.qvel[:] = 0.0

    def set_pose(self, pose: np.ndarray) -> None:
        self.data.qpos[:3] = pose
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def pose(self) -> np.ndarray:
        return self.data.qpos[:3].astype(np.float32)

    def step(self, action: np.ndarray, middle: int) -> None:
        """Push with force (a0, a1) at the middle cell and torques a2 at the first and a3 at the last cell.

        On one rigid body a torque acts the same wherever it is applied, so the two torques add up.
        """
        force = np.asarray(action[:2], np.float64)
        torque = float(action[2] + action[3])
        substeps = round(PUSH_SECONDS / TIMESTEP / FORCE_UPDATES)
        for _ in range(FORCE_UPDATES):
            arm = self._world_offset(middle)
            wrench = np.zeros(6)
            wrench[:2] = force
            wrench[5] = torque + arm[0] * force[1] - arm[1] * force[0]
            self.data.xfrc_applied[self._body] = wrench
            mujoco.mj_step(self.model, self.data, nstep=substeps)
        self.data.xfrc_applied[self._body] = 0.0
        mujoco.mj_step(self.model, self.data, nstep=round(SETTLE_SECONDS / TIMESTEP))
        self.data.qvel[:] = 0.0
        self.data.qpos[2] = (self.data.qpos[2] + np.pi) % (2 * np.pi) - np.pi
        mujoco.mj_forward(self.model, self.data)

    def _world_offset(self, cell: int) -> np.ndarray:
        yaw = float(self.data.qpos[2])
        c, s = np.cos(yaw), np.sin(yaw)
        x, y = self.offsets[cell]
        return np.array([c * x - s * y, s * x + c * y])

    def penetration(self) -> float:
        """Deepest cell-wall overlap found by MuJoCo's collision detection (0.0 when apart)."""
        mujoco.mj_forward(self.model, self.data)
        cells = set(self._cell_ids.tolist())
        depths = [
            -float(contact.dist)
            for contact in self.data.contact[: self.data.ncon]
            if (int(contact.geom1) in cells and int(contact.geom2) in self._wall_ids)
            or (int(contact.geom2) in cells and int(contact.geom1) in self._wall_ids)
        ]
        return max([0.0, *depths])

    def render(self) -> np.ndarray:
        return self._view.render(self.data, self._option)

    def close(self) -> None:
        self._view.close()
