"""The obstacle scene as MJCF."""

from __future__ import annotations

from stages.domains.mujoco_scene import block_scene_xml
from stages.domains.obstacle import geometry as geo

_LINK_BODIES = "\n".join(
    f"""    <body name="link{i}" mocap="true" pos="0 0 {geo.BLOCK_HALF}">
      <geom name="link{i}" type="capsule" size="{geo.LINK_RADIUS} 0.1" material="obstacle"
            contype="1" conaffinity="1" margin="0" group="0"/>
    </body>"""
    for i in range(3)
)

_XML = block_scene_xml(
    "obstacle", geo.TABLE_HALF, geo.BLOCK_HALF, obstacle="obstacle", obstacle_bodies=_LINK_BODIES
)
