import numpy as np

from stages.data.images import wrapped_strip
from stages.evaluation.plan_map import PLAN_COLOUR, TRAJECTORY_COLOUR, agent_points, draw_plan_map


def block_at(row: int, col: int, side: int = 64) -> np.ndarray:
    image = np.full((side, side, 3), 200, np.uint8)
    image[row - 3 : row + 3, col - 3 : col + 3] = (30, 200, 30)
    return image


def test_agent_points_are_block_centres_as_fractions_and_nan_without_a_block() -> None:
    images = np.stack([block_at(16, 48), np.full((64, 64, 3), 200, np.uint8)])
    points = agent_points("wall", images)
    assert np.allclose(points[0], [15.5 / 64, 47.5 / 64])
    assert np.isnan(points[1]).all()


def test_each_domain_locates_its_own_agent() -> None:
    """Insertion's agent is blue: the block-wall's green segmentation would see nothing there."""
    image = np.full((64, 64, 3), 200, np.uint8)
    image[20:32, 40:52] = (30, 30, 220)
    point = agent_points("insertion", image[None])[0]
    assert np.allclose(point, [25.5 / 64, 45.5 / 64])
    assert np.isnan(agent_points("wall", image[None])).all()


def test_plan_map_draws_plan_and_trajectory_over_the_context() -> None:
    context = np.full((64, 64, 3), 200, np.uint8)
    plan = np.array([[0.2, 0.2], [0.5, 0.5], [0.8, 0.2]], np.float32)
    trajectory = np.array([[0.2, 0.8], [0.8, 0.8]], np.float32)
    nodes = np.array([[0.1, 0.9], [np.nan, np.nan]], np.float32)
    image = draw_plan_map(context, nodes, plan, trajectory, size=256)
    assert image.shape == (256, 256, 3)
    assert np.all(image[int(0.5 * 256), int(0.5 * 256)] == PLAN_COLOUR)
    assert np.all(image[128, int(0.8 * 256)] == TRAJECTORY_COLOUR)
    assert np.all(image[10, 10] == 200)
    assert np.all(draw_plan_map(context, nodes[:0], plan[:0], trajectory[:0], size=256) == 200)


def test_wrapped_strip_wraps_into_rows_of_equal_width() -> None:
    images = np.zeros((11, 64, 64, 3), np.uint8)
    wrapped = wrapped_strip(images, per_row=4, scale=1, gap=2)
    assert wrapped.shape == (3 * 64 + 2 * 2, 4 * 64 + 3 * 2, 3)
    assert wrapped_strip(images[:3], per_row=4, scale=1, gap=2).shape == (64, 3 * 64 + 2 * 2, 3)
