from __future__ import annotations

import numpy as np
import pytest

from stages.core import seeds
from stages.core.seeds import context_rng
from stages.data.tasks import Task, task_from_json
from stages.domains.maze import agent_pixel
from stages.domains.maze.domain import MazeDomain
from stages.domains.maze.layout import decode
from stages.domains.maze.spec import MAX_STEP, SPEC
from stages.domains.segmentation import green_mask


def test_a_task_survives_the_task_file_format(domain: MazeDomain) -> None:
    context, start, goal = domain.sample_test_task(seeds.test_task_rng(0), 0)
    data = Task("maze", context, start, goal).to_json(domain)
    assert set(data["context"]) == {"maze_map"} and np.array(data["context"]["maze_map"]).shape == (7, 7)
    assert data["start"] == {"ball_xy": [float(v) for v in start[:2]]}
    back = task_from_json(data, "task")
    assert np.array_equal(back.context, context)
    assert np.array_equal(back.start, start) and np.array_equal(back.goal, goal)


def test_the_success_threshold_is_pointmazes_own_rule(domain: MazeDomain) -> None:
    rng = context_rng(0, 0)
    context = domain.sample_context(rng)
    goal = domain.sample_state(context, rng)
    domain.reset(context, goal)
    for gap in (0.0, 0.3, 0.449, 0.451, 0.6, 2.0):
        state = goal + np.array([gap, 0.0, 0.0, 0.0], np.float32)
        expected = domain.distance(state, goal) <= SPEC.success_threshold
        assert domain.reached(state, goal) is expected


def test_observations_show_the_ball_where_it_is_and_the_context_image_shows_none(domain: MazeDomain) -> None:
    rng = context_rng(0, 1)
    context = domain.sample_context(rng)
    state = domain.sample_state(context, rng)
    domain.reset(context, state)
    image, context_image = domain.render(), domain.render_context()
    assert image.shape == context_image.shape == (64, 64, 3) and image.dtype == np.uint8
    found = agent_pixel(image)
    assert found is not None
    assert np.linalg.norm(found - domain.world_to_pixel(state[:2])) < 1.0
    assert not green_mask(context_image).any()
    reddish = (context_image[..., 0].astype(int) - context_image[..., 1:].max(-1)) > 100
    assert not reddish.any(), "the goal marker is hidden"
    assert np.array_equal(domain.render(), image), "rendering the context image leaves the scene as it was"


def test_steps_keep_the_ball_out_of_walls_and_within_one_step(domain: MazeDomain) -> None:
    rng = context_rng(0, 2)
    context = domain.sample_context(rng)
    domain.reset(context, domain.sample_state(context, rng))
    states = [domain.state]
    for action in rng.uniform(-1, 1, size=(60, 2)):
        states.append(domain.step(action))
    moves = np.linalg.norm(np.diff(np.stack(states)[:, :2], axis=0), axis=1)
    assert moves.max() <= MAX_STEP and moves.max() > 0.2
    assert all(domain.validate_state(context, state) is None for state in states)


def test_exploration_leaves_the_state_and_replays_exactly(domain: MazeDomain) -> None:
    rng = context_rng(0, 3)
    context = domain.sample_context(rng)
    start = domain.sample_state(context, rng)
    domain.reset(context, start)
    actions = domain.sample_actions(rng, 20)
    assert actions.shape == (20, 2) and actions.dtype == np.float32 and np.all(np.abs(actions) <= 1)
    assert np.array_equal(domain.state, start)
    runs = []
    for _ in range(2):
        domain.reset(context, start)
        runs.append(np.stack([domain.step(action) for action in actions]))
    assert np.array_equal(runs[0], runs[1])


def test_validate_state_refuses_walls_and_the_outside(domain: MazeDomain) -> None:
    context = domain.sample_context(context_rng(0, 4))
    maze_map = decode(context)
    wall = np.argwhere(maze_map[1:-1, 1:-1] == 1)[0] + 1
    centre = np.array([wall[1] + 0.5 - 3.5, 3.5 - (wall[0] + 0.5), 0, 0], np.float32)
    assert "in a wall" in str(domain.validate_state(context, centre))
    assert "outside the 7x7 maze" in str(domain.validate_state(context, np.array([9, 0, 0, 0], np.float32)))
    with pytest.raises(ValueError, match="in a wall"):
        domain.reset(context, centre)


def test_other_sizes_and_open_borders_are_warned_about(domain: MazeDomain) -> None:
    small = domain.context_from_json({"maze_map": [[1, 1, 1, 1], [1, 0, 0, 0], [1, 1, 1, 1]]})
    warnings = domain.context_warnings(small)
    assert any("3x4 cells" in w for w in warnings) and any("border" in w for w in warnings)
    assert domain.context_warnings(domain.sample_context(context_rng(0, 0))) == []


def test_the_registry_builds_the_maze() -> None:
    from stages.domains import domain_names, domain_spec, make_domain

    assert "maze" in domain_names() and domain_spec("maze") is SPEC
    built = make_domain("maze")
    assert isinstance(built, MazeDomain)
    built.close()
