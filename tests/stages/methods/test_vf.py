import numpy as np
import pytest
import torch

from stages.domains.segmentation import COLOUR_MARGIN
from stages.methods.vf import NO_AGENT_DISTANCE, colour_centre_distance, green_centre, pixel_mse
from stages.nets.layers import to_tensor

SIDE = 32
GREY = (200, 200, 200)


def scene(block_rows: slice | None, block_cols: slice | None, wall: bool = True) -> np.ndarray:
    image = np.full((SIDE, SIDE, 3), GREY, np.uint8)
    if wall:
        image[10:22, 15:17] = (200, 30, 30)
    if block_rows is not None and block_cols is not None:
        image[block_rows, block_cols] = (30, 200, 30)
    return image


def batch(*images: np.ndarray) -> torch.Tensor:
    return to_tensor(np.stack(images))


def test_green_centre_of_a_square_is_its_middle() -> None:
    centres, total = green_centre(batch(scene(slice(4, 8), slice(20, 26))))
    assert centres[0].tolist() == pytest.approx([6 / SIDE, 23 / SIDE])
    assert total[0].item() == pytest.approx(4 * 6 * (200 - 30 - COLOUR_MARGIN) / 255, rel=1e-5)


def test_colour_centre_distance_is_the_distance_between_block_centres() -> None:
    goal = batch(scene(slice(4, 8), slice(4, 8)))
    frames = batch(
        scene(slice(4, 8), slice(4, 8)),
        scene(slice(4, 8), slice(16, 20)),
        scene(slice(16, 20), slice(16, 20)),
    )
    distance = colour_centre_distance(frames, goal)
    assert distance.tolist() == pytest.approx([0.0, 12 / SIDE, 12 * 2**0.5 / SIDE], abs=1e-6)


def test_red_wall_does_not_count_and_a_missing_block_costs_the_most() -> None:
    goal = batch(scene(slice(4, 8), slice(4, 8)))
    assert colour_centre_distance(batch(scene(None, None)), goal).item() == pytest.approx(NO_AGENT_DISTANCE)
    with_wall, _ = green_centre(batch(scene(slice(4, 8), slice(4, 8), wall=True)))
    without, _ = green_centre(batch(scene(slice(4, 8), slice(4, 8), wall=False)))
    assert torch.allclose(with_wall, without)


def test_pixel_mse_is_zero_on_the_goal_and_grows_with_difference() -> None:
    goal = batch(scene(slice(4, 8), slice(4, 8)))
    frames = batch(
        scene(slice(4, 8), slice(4, 8)), scene(slice(4, 8), slice(6, 10)), scene(slice(20, 24), slice(20, 24))
    )
    mse = pixel_mse(frames, goal)
    assert mse[0] == 0 and 0 < mse[1] < mse[2]


def test_foresight_episode_plans_predicted_frames_and_executes_part_of_them() -> None:
    from stages.control.episode import Limits
    from stages.core.config import ForesightConfig
    from stages.data.tasks import held_out_task
    from stages.domains import make_domain
    from stages.methods.vf import foresight_episode
    from stages.nets.video import VideoPredictor

    torch.manual_seed(0)
    domain = make_domain("wall")
    model = VideoPredictor(32, (8, 16), domain.spec.action_dim, domain.spec.action_bound, 4).eval()
    config = ForesightConfig(horizon=6, iterations=2, samples=16, elites=4, act_steps=4)
    task = held_out_task(domain, "test", 1)
    limits = Limits(max_steps=10, replan_every=10, threshold=0.01, tight_threshold=None, stall_steps=30)
    episode = foresight_episode(domain, task, model, pixel_mse, config, limits, np.random.default_rng(0))
    assert episode.steps == 10 and len(episode.plans) == 3 == len(episode.plan_seconds)  # 4 + 4 + 2 actions
    assert all(plan.images.shape == (7, 32, 32, 3) for plan in episode.plans)
    assert np.abs(np.stack(episode.actions)).max() <= domain.spec.action_bound
    assert set(episode.scores[0]) == {"fidelity", "feasibility", "completeness"}

    at_goal = held_out_task(domain, "test", 1)
    at_goal = type(at_goal)(at_goal.domain, at_goal.context, at_goal.goal, at_goal.goal)
    reached = foresight_episode(domain, at_goal, model, pixel_mse, config, limits, np.random.default_rng(0))
    assert reached.success and reached.steps == 0 and len(reached.plans) == 1
    domain.close()
