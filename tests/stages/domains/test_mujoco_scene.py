"""Behaviour of the shared scene pieces: the top-down table model, its pixel mapping and the renderer."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from stages.domains.mujoco_scene import (
    AGENT_GROUP,
    RED,
    CameraRenderer,
    table_pixel,
    top_down_table_xml,
    view_option,
)

TABLE_HALF = 0.5
SIZE = 50
MARKER = np.array([0.21, -0.31])
"""A 0.1 wide box whose edges fall on pixel edges at this image size."""


@pytest.fixture
def scene() -> Iterator[tuple[mujoco.MjData, CameraRenderer]]:
    """A table with a red marker box in the agent's group, and a renderer of its top camera."""
    marker = (
        f'    <geom name="marker" type="box" size="0.05 0.05 0.05" pos="{MARKER[0]} {MARKER[1]} 0.05" '
        f'material="marker" group="{AGENT_GROUP}"/>'
    )
    model = mujoco.MjModel.from_xml_string(top_down_table_xml("test", TABLE_HALF, {"marker": RED}, marker))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    view = CameraRenderer(model, "top", SIZE)
    yield data, view
    view.close()


def test_the_table_fills_the_image_and_a_body_appears_where_table_pixel_says(
    scene: tuple[mujoco.MjData, CameraRenderer],
) -> None:
    data, view = scene
    image = view.render(data, view_option())
    red = (image[..., 0] > 150) & (image[..., 1] < 80)
    rows, cols = np.nonzero(red)
    np.testing.assert_allclose(
        [rows.mean(), cols.mean()], table_pixel(MARKER, TABLE_HALF, 2 * TABLE_HALF / SIZE), atol=1e-6
    )
    assert red.sum() == 25
    context = view.render(data, view_option(hide_groups=[AGENT_GROUP]))
    assert len(np.unique(context.reshape(-1, 3), axis=0)) == 1


def test_closing_the_renderer_keeps_the_image(scene: tuple[mujoco.MjData, CameraRenderer]) -> None:
    data, view = scene
    first = view.render(data, view_option())
    view.close()
    np.testing.assert_array_equal(view.render(data, view_option()), first)


def test_view_option_switches_groups_and_sites() -> None:
    option = view_option(show_groups=[3], hide_groups=[0], sites=False)
    assert option.geomgroup[3] == 1 and option.geomgroup[0] == 0 and option.geomgroup[1] == 1
    assert not np.any(option.sitegroup)
    assert np.array_equal(view_option().geomgroup, mujoco.MjvOption().geomgroup)
