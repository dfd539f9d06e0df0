"""Behaviour of the block-wall domain: contact handling, rendering, task sampling and serialisation."""

from __future__ import annotations

import numpy as np
import pytest

from stages.domains import domain_names, domain_spec, make_domain
from stages.domains.boxes import segment_hits_box
from stages.domains.segmentation import SceneGeometry
from stages.domains.wall.domain import WallDomain
from stages.domains.wall.geometry import INFLATED_HALF, STATE_LIMIT, overlaps
from stages.domains.wall.scores import geometry
from stages.domains.wall.tasks import sample_task
from tests.helpers import pure_colour

CENTRE = np.array([0.0, 0.0], np.float32)


def test_registry_builds_wall_and_rejects_unknown_names() -> None:
    assert "wall" in domain_names()
    made = make_domain("wall")
    assert isinstance(made, WallDomain)
    assert made.spec is domain_spec("wall")
    made.close()
    with pytest.raises(ValueError, match="unknown domain 'moon'; known: .*wall"):
        make_domain("moon")
    with pytest.raises(ValueError, match="unknown domain 'moon'"):
        domain_spec("moon")


def test_random_walks_never_enter_the_wall(domain: WallDomain) -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        context = domain.sample_context(rng)
        domain.reset(context, domain.sample_state(context, rng))
        for _ in range(100):
            state = domain.step(rng.uniform(-0.2, 0.2, size=2))
            assert not overlaps(context, state)
            assert domain.penetration() <= 1e-6
            assert np.all(np.abs(state) <= STATE_LIMIT)


def test_walks_hugging_the_wall_never_enter_it(domain: WallDomain) -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        context = domain.sample_context(rng)
        side = -1.0 if context[0] > 0 else 1.0
        domain.reset(context, context + np.array([side * 0.25, 0.0], np.float32))
        for _ in range(100):
            push = np.array([-side * 0.05, rng.uniform(-0.05, 0.05)])
            state = domain.step(push)
            assert not overlaps(context, state)
            assert domain.penetration() <= 1e-6


def test_penetration_reports_mujoco_overlap(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([-0.3, 0.0], np.float32))
    assert domain.penetration() == 0.0
    domain.data.qpos[0] = -0.15
    assert domain.penetration() == pytest.approx(0.03, abs=1e-6)
    domain.reset(CENTRE, np.array([-0.3, 0.0], np.float32))


def test_straight_push_stops_at_the_face(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([-0.4, 0.1], np.float32))
    for _ in range(20):
        state = domain.step(np.array([0.05, 0.0]))
    assert state[0] == pytest.approx(-INFLATED_HALF[0], abs=1e-5)
    assert state[1] == pytest.approx(0.1, abs=1e-6)


def test_diagonal_push_slides_along_the_face(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([-0.3, -0.2], np.float32))
    ys = [float(domain.step(np.array([0.05, 0.02]))[1]) for _ in range(10)]
    assert np.all(np.diff(ys) == pytest.approx(0.02, abs=1e-6))
    assert domain.step(np.array([0.05, 0.02]))[0] == pytest.approx(-INFLATED_HALF[0], abs=1e-5)


def test_push_from_below_stops_at_the_end_face(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([0.0, -0.6], np.float32))
    for _ in range(20):
        state = domain.step(np.array([0.0, 0.05]))
    assert state[1] == pytest.approx(-INFLATED_HALF[1], abs=1e-5)


def test_actions_are_clipped(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([-0.5, -0.5], np.float32))
    state = domain.step(np.array([-1.0, 3.0]))
    np.testing.assert_allclose(state, [-0.55, -0.45], atol=1e-6)


def test_block_stays_on_the_table(domain: WallDomain) -> None:
    domain.reset(CENTRE, np.array([0.6, 0.6], np.float32))
    for _ in range(10):
        state = domain.step(np.array([0.05, 0.05]))
    np.testing.assert_allclose(state, [STATE_LIMIT, STATE_LIMIT], atol=1e-6)


def test_renders_show_block_only_in_render(domain: WallDomain) -> None:
    domain.reset(np.array([0.2, 0.1], np.float32), np.array([-0.4, 0.3], np.float32))
    scene, context = domain.render(), domain.render_context()
    for image in (scene, context):
        assert image.shape == (64, 64, 3) and image.dtype == np.uint8
        assert pure_colour(image, 0).sum() > 50
    assert pure_colour(scene, 1).sum() > 50
    assert pure_colour(context, 1).sum() == 0
    assert pure_colour(domain.render(), 1).sum() == pure_colour(scene, 1).sum()


@pytest.mark.parametrize("xy", [(-0.4, 0.3), (0.5, -0.55), (0.0, 0.6), (-0.63, -0.21)])
def test_world_to_pixel_matches_rendered_block(domain: WallDomain, xy: tuple[float, float]) -> None:
    state = np.array(xy, np.float32)
    domain.reset(CENTRE, state)
    rows, cols = np.nonzero(pure_colour(domain.render(), 1))
    centroid = np.array([rows.mean(), cols.mean()])
    assert np.abs(centroid - domain.world_to_pixel(state)).max() < 1.0


def test_world_to_pixel_geometry(domain: WallDomain) -> None:
    corners = np.array([[-0.8, 0.8], [0.8, -0.8]])
    np.testing.assert_allclose(domain.world_to_pixel(corners), [[-0.5, -0.5], [63.5, 63.5]])
    assert domain.world_to_pixel(np.zeros((3, 4, 2))).shape == (3, 4, 2)
    assert domain.metres_per_pixel == pytest.approx(1.6 / 64)


@pytest.mark.parametrize("seed", range(50))
def test_blocked_tasks_straddle_the_wall(domain: WallDomain, seed: int) -> None:
    context, start, goal = sample_task(domain, np.random.default_rng(seed), blocked=True)
    for vector in (context, start, goal):
        assert vector.shape == (2,) and vector.dtype == np.float32
    assert (start[0] - context[0]) * (goal[0] - context[0]) < 0
    assert domain.validate_state(context, start) is None
    assert domain.validate_state(context, goal) is None
    assert segment_hits_box(start, goal, context, INFLATED_HALF)
    assert domain.distance(start, goal) >= 0.5
    assert -0.5 <= context[0] <= 0.5 and -0.26 <= context[1] <= 0.26


def test_open_tasks_are_valid_and_far_enough(domain: WallDomain) -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        context, start, goal = sample_task(domain, rng, blocked=False)
        assert domain.validate_state(context, start) is None
        assert domain.validate_state(context, goal) is None
        assert domain.distance(start, goal) >= 0.3


def test_test_split_alternates_blocked_and_open_tasks(domain: WallDomain) -> None:
    for index in range(6):
        context, start, goal = domain.sample_test_task(np.random.default_rng(index), index)
        assert domain.task_labels(context, start, goal) == {"blocked": index % 2 == 0}


def test_exploration_is_uniform_within_the_action_bound(domain: WallDomain) -> None:
    actions = domain.sample_actions(np.random.default_rng(0), 2000)
    assert actions.shape == (2000, 2) and actions.dtype == np.float32
    assert np.abs(actions).max() <= 0.05 and np.abs(actions).max() > 0.049
    assert abs(float(actions.mean())) < 0.003


def test_plan_scores_use_the_wall_scene_scale() -> None:
    step = 0.05 * 2**0.5
    assert geometry(32) == SceneGeometry(metres_per_pixel=1.6 / 32, block_side_m=0.24, max_step_m=step)


def test_segment_hits_box_cases() -> None:
    centre, half = np.zeros(2), INFLATED_HALF
    assert segment_hits_box(np.array([-0.5, 0.0]), np.array([0.5, 0.1]), centre, half)
    assert not segment_hits_box(np.array([-0.5, 0.5]), np.array([0.5, 0.5]), centre, half)
    assert not segment_hits_box(np.array([-0.5, 0.0]), np.array([-0.3, 0.0]), centre, half)
    assert segment_hits_box(np.array([0.0, -0.6]), np.array([0.0, 0.6]), centre, half)


def test_distance_is_euclidean(domain: WallDomain) -> None:
    assert domain.distance(np.array([0.0, 0.0]), np.array([0.3, 0.4])) == pytest.approx(0.5)


def test_json_round_trips(domain: WallDomain) -> None:
    context, state = np.array([0.25, -0.125], np.float32), np.array([-0.5, 0.375], np.float32)
    context_json, state_json = domain.context_to_json(context), domain.state_to_json(state)
    assert context_json == {"wall_xy": [0.25, -0.125]}
    assert state_json == {"block_xy": [-0.5, 0.375]}
    assert all(type(value) is float for value in context_json["wall_xy"] + state_json["block_xy"])
    np.testing.assert_array_equal(domain.context_from_json(context_json), context)
    np.testing.assert_array_equal(domain.state_from_json(state_json), state)
    assert domain.state_from_json(state_json).dtype == np.float32


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({}, "missing key 'wall_xy'"),
        ({"wall_xy": [0.1]}, "'wall_xy' must be a list of 2 finite numbers"),
        ({"wall_xy": ["a", "b"]}, "'wall_xy' must be a list of 2 numbers"),
        ({"wall_xy": [0.1, float("nan")]}, "'wall_xy' must be a list of 2 finite numbers"),
        ({"wall_xy": [0.1, 0.6]}, "off the table"),
    ],
)
def test_context_from_json_rejects_bad_input(
    domain: WallDomain, data: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        domain.context_from_json(data)


def test_state_from_json_rejects_bad_input(domain: WallDomain) -> None:
    with pytest.raises(ValueError, match="missing key 'block_xy'"):
        domain.state_from_json({"wall_xy": [0.0, 0.0]})
    with pytest.raises(ValueError, match="'block_xy' must be a list of 2 finite numbers"):
        domain.state_from_json({"block_xy": [0.0, 0.0, 0.0]})


def test_validate_state_catches_overlap_and_range(domain: WallDomain) -> None:
    assert domain.validate_state(CENTRE, np.array([-0.18, 0.0])) is None
    assert "overlaps the wall" in (domain.validate_state(CENTRE, np.array([-0.17, 0.41])) or "")
    assert "outside" in (domain.validate_state(CENTRE, np.array([0.7, 0.0])) or "")
    with pytest.raises(ValueError, match="overlaps the wall"):
        domain.reset(CENTRE, np.array([0.1, 0.1], np.float32))


def test_close_frees_the_renderer_and_rendering_restarts() -> None:
    wall = WallDomain()
    first = wall.render()
    wall.close()
    np.testing.assert_array_equal(wall.render(), first)
    wall.close()
