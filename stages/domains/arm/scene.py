"""The arm scene: metaworld's Sawyer arm over a 0.9 x 0.7 table with a thin red wall and a green block.

The robot (its bodies, joints, meshes and the mocap body that drives the hand) comes from the installed
package's `xyz_base` files; the table, the wall, the block, the camera, the welds and the colours are ours.
"""

from __future__ import annotations

import functools
from pathlib import Path

import mujoco
import numpy as np

from stages.domains.arm.assets import sawyer_assets
from stages.domains.mujoco_scene import visual_xml

TABLE_CENTRE = np.array([0.0, 0.6])
TABLE_HALF = np.array([0.45, 0.35])
"""The paper's 0.9 x 0.7 table, its top at z = 0, in front of the robot's base at the origin."""
WALL_CENTRE = np.array([-0.15, 0.6])
WALL_HALF = np.array([0.30, 0.01])
"""A 2 cm thin wall from the table's edge at x = -0.45 to x = 0.15, leaving a 0.3 m gap beyond x = 0.15."""
WALL_HEIGHT = 0.08
BLOCK_HALF = 0.03
HAND_Z = 0.055
"""Height of the hand's mocap body: the finger pads then reach from 1 cm above the table to above the wall."""
HOME = np.array([0.0, 0.6, 0.25])
"""Where every reset starts moving the hand from, above the wall."""
HAND_QUAT = np.array([0.5, -0.5, 0.5, 0.5])
"""Gripper pointing down with its fingers opening along x, so the camera sees the block between them."""
CAMERA_ELEVATION_DEG = 50.0
CAMERA_DISTANCE = 1.6
CAMERA_VIEW_HEIGHT = 0.95
"""Vertical extent (metres) of the orthographic camera that looks at the table from beyond its far edge."""

TABLE_RGBA = (0.8, 0.8, 0.8, 1)
WALL_RGBA = (0.8, 0.0, 0.0, 1)
BLOCK_RGBA = (0.0, 0.8, 0.0, 1)
GRIPPER_RGBA = (0.1, 0.3, 1.0, 1)
ROBOT_RGB = (0.35, 0.35, 0.4)
GRIPPER_BODIES = ("right_hand", "hand", "rightclaw", "leftclaw", "rightpad", "leftpad")
BLOCK_GROUP = 3
"""Geom group of the block: the context image is rendered with it switched off."""
ROBOT_GROUPS = (1, 4)
"""Geom groups of the robot's visual and collision geoms, also off in the context image."""

# Collision bits: table and block share bit 2; the wall has bits 1 and 2, so it stops the block and the
# gripper's claws and pads (bit 1) while the gripper passes over the block and the table.
_TABLE_BITS = 'contype="2" conaffinity="2"'
_WALL_BITS = 'contype="3" conaffinity="3"'
_BLOCK_BITS = 'contype="2" conaffinity="2"'


@functools.cache
def camera_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position and the right, up and backward axes of the camera, looking at the table centre (read-only
    arrays, computed once)."""
    elevation = np.radians(CAMERA_ELEVATION_DEG)
    backward = np.array([0.0, np.cos(elevation), np.sin(elevation)])
    right = np.array([-1.0, 0.0, 0.0])
    up = np.cross(backward, right)
    position = np.array([TABLE_CENTRE[0], TABLE_CENTRE[1], 0.0]) + CAMERA_DISTANCE * backward
    for axis in (position, right, up, backward):
        axis.setflags(write=False)
    return position, right, up, backward


def _vec(values: np.ndarray | tuple[float, ...]) -> str:
    return " ".join(f"{float(v):.6g}" for v in values)


def scene_xml(assets: Path) -> str:
    position, right, up, _ = camera_axes()
    base = assets / "objects" / "assets"
    return f"""
<mujoco model="arm">
  <compiler meshdir="{assets / "sawyer_xyz"}" angle="radian"/>
  <option timestep="0.0025"/>
  <include file="{base / "xyz_base_dependencies.xml"}"/>
{visual_xml(ambient=0.4, diffuse=0.6)}
  <worldbody>
    <camera name="view" pos="{_vec(position)}" xyaxes="{_vec(right)} {_vec(up)}"
            projection="orthographic" fovy="{CAMERA_VIEW_HEIGHT}"/>
    <geom name="table" type="box" size="{_vec(TABLE_HALF)} 0.02" pos="{_vec(TABLE_CENTRE)} -0.02"
          rgba="{_vec(TABLE_RGBA)}" {_TABLE_BITS}/>
    <geom name="wall" type="box" size="{_vec(WALL_HALF)} {WALL_HEIGHT / 2}"
          pos="{_vec(WALL_CENTRE)} {WALL_HEIGHT / 2}" rgba="{_vec(WALL_RGBA)}" {_WALL_BITS}/>
    <body name="block" pos="{_vec(TABLE_CENTRE)} {BLOCK_HALF}">
      <freejoint name="block"/>
      <inertial pos="0 0 0" mass="0.1" diaginertia="6e-5 6e-5 6e-5"/>
      <geom name="block" type="box" size="{BLOCK_HALF} {BLOCK_HALF} {BLOCK_HALF}" rgba="{_vec(BLOCK_RGBA)}"
            group="{BLOCK_GROUP}" {_BLOCK_BITS}/>
    </body>
    <include file="{base / "xyz_base.xml"}"/>
  </worldbody>
  <equality>
    <weld name="drive" body1="mocap" body2="hand" solref="0.02 1" relpose="0 0 0 1 0 0 0"/>
    <weld name="grasp" body1="hand" body2="block" solref="0.02 1" relpose="0 0 0 1 0 0 0" active="false"/>
  </equality>
</mujoco>
"""


def recolour(model: mujoco.MjModel) -> None:
    """Blue gripper fingers and a grey robot, so that only the block is green and only the wall is red."""
    ours = {model.geom(name).id for name in ("table", "wall", "block")}
    gripper = {model.body(name).id for name in GRIPPER_BODIES}
    for geom in range(model.ngeom):
        if geom in ours:
            continue
        if int(model.geom_bodyid[geom]) in gripper:
            model.geom_rgba[geom] = GRIPPER_RGBA
        else:
            model.geom_rgba[geom, :3] = ROBOT_RGB


def build_model() -> mujoco.MjModel:
    model = mujoco.MjModel.from_xml_string(scene_xml(sawyer_assets()))
    recolour(model)
    return model
