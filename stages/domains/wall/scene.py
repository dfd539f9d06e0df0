"""The block-wall scene as MJCF."""

from __future__ import annotations

from stages.domains.mujoco_scene import block_scene_xml
from stages.domains.wall.geometry import (
    BLOCK_HALF,
    TABLE_HALF,
    WALL_HALF,
)

_XML = block_scene_xml(
    "wall",
    TABLE_HALF,
    BLOCK_HALF,
    obstacle="wall",
    obstacle_bodies=f"""    <body name="wall" mocap="true" pos="0 0 {BLOCK_HALF}">
      <geom name="wall" type="box" size="{WALL_HALF[0]} {WALL_HALF[1]} {BLOCK_HALF}" material="wall"
            contype="1" conaffinity="1" margin="0" group="0"/>
    </body>""",
)
