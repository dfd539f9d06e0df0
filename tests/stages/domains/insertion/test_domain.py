"""The insertion domain: wall contacts, passing the opening, rendering, tasks, JSON and success."""

from __future__ import annotations

import numpy as np
import pytest

from stages.domains.insertion.domain import (
    CONTEXT_DIM,
    InsertionDomain,
    decode_shape,
    encode_shape,
    mean_cell_distance,
)
from stages.domains.insertion.exploration import aligned_start, fits_opening
from stages.domains.insertion.geometry import (
    CELL,
    TABLE_HALF,
    WALL_HALF_THICKNESS,
    cell_corners,
    on_table,
    overlaps_wall,
    side_of_wall,
)
from stages.domains.insertion.shapes import TEST_CELL_COUNTS, TRAIN_CELL_COUNTS, sample_shape
from tests.helpers import pure_colour

PENETRATION_TOLERANCE = 1e-3
"""Soft contacts let a pushed cell sink this far into the wall at most (2% of a cell)."""
BAR = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]])
ELL = np.array([[0, 0], [1, 0], [2, 0], [2, 1]])


def _blue(image: np.ndarray) -> np.ndarray:
    red, green, blue = (image[..., channel].astype(int) for channel in range(3))
    return (blue > 150) & (red < 80) & (green < 120)


def test_context_vector_round_trips_the_cells() -> None:
    cells = np.array([[0, 0], [0, 1], [-1, 1], [-1, 2]])
    context = encode_shape(cells)
    assert context.shape == (CONTEXT_DIM,) and context.dtype == np.float32
    np.testing.assert_array_equal(decode_shape(context), cells)


def test_training_contexts_are_connected_passable_and_never_of_test_size(domain: InsertionDomain) -> None:
    rng = np.random.default_rng(0)
    counts = set()
    for _ in range(200):
        context = domain.sample_context(rng)
        cells = decode_shape(context)
        counts.add(len(cells))
        np.testing.assert_array_equal(domain.context_from_json({"cells": cells.tolist()}), context)
    assert counts == set(TRAIN_CELL_COUNTS)


def test_pushing_into_the_wall_never_enters_it(domain: InsertionDomain) -> None:
    rng = np.random.default_rng(1)
    for _ in range(12):
        context = domain.sample_context(rng)
        cells = decode_shape(context)
        start = domain.sample_pose_on_side(context, -1, rng)
        domain.reset(context, start)
        for _ in range(40):
            action = np.array([0.05, rng.uniform(-0.05, 0.05), *rng.uniform(-0.05, 0.05, size=2)])
            pose = domain.step(action)
            assert domain.penetration() <= PENETRATION_TOLERANCE
            assert on_table(cells, pose)


def test_exploration_trajectories_never_enter_the_wall(domain: InsertionDomain) -> None:
    rng = np.random.default_rng(2)
    for _ in range(10):
        context = domain.sample_context(rng)
        domain.reset(context, domain.sample_state(context, rng))
        for action in domain.sample_actions(rng, 30):
            domain.step(action)
            assert domain.penetration() <= PENETRATION_TOLERANCE


def test_penetration_reports_mujoco_overlap(domain: InsertionDomain) -> None:
    context = encode_shape(BAR)
    domain.reset(context, np.array([-0.2, 0.2, 0.0], np.float32))
    assert domain.penetration() == 0.0
    domain.scene.set_pose(np.array([-0.12, 0.2, 0.0]))
    assert domain.penetration() == pytest.approx(-0.12 + 2.5 * CELL + WALL_HALF_THICKNESS, abs=1e-6)


def test_a_lined_up_shape_passes_the_opening_and_a_crosswise_one_does_not(domain: InsertionDomain) -> None:
    context = encode_shape(BAR)
    domain.reset(context, np.array([-0.25, 0.0, 0.0], np.float32))
    for _ in range(25):
        pose = domain.step(np.array([0.05, 0.0, 0.0, 0.0]))
    assert side_of_wall(BAR, pose) == 1
    domain.reset(context, np.array([-0.15, 0.0, np.pi / 2], np.float32))
    for _ in range(25):
        pose = domain.step(np.array([0.05, 0.0, 0.0, 0.0]))
    assert side_of_wall(BAR, pose) == -1
    assert pose[0] < -WALL_HALF_THICKNESS


def _push_holding_yaw(domain: InsertionDomain, pose: np.ndarray, force_x: float, steps: int) -> np.ndarray:
    """Push along x, turning against any drift of the yaw from where it started."""
    target = float(pose[2])
    for _ in range(steps):
        drift = (float(pose[2]) - target + np.pi) % (2 * np.pi) - np.pi
        torque = np.clip(-0.5 * drift, -0.05, 0.05)
        pose = domain.step(np.array([force_x, 0.0, torque, torque]))
    return pose


@pytest.mark.parametrize("n", TEST_CELL_COUNTS)
def test_every_test_shape_passes_when_lined_up(domain: InsertionDomain, n: int) -> None:
    rng = np.random.default_rng(n)
    for _ in range(3):
        cells = sample_shape(n, rng)
        start = None
        while start is None:
            start = aligned_start(cells, 0.0, 0.0, rng)
        domain.reset(encode_shape(cells), start)
        side = side_of_wall(cells, start)
        pose = _push_holding_yaw(domain, start, -side * 0.05, 30)
        assert side_of_wall(cells, pose) == -side


def test_a_step_settles_and_actions_are_clipped(domain: InsertionDomain) -> None:
    context = encode_shape(ELL)
    domain.reset(context, np.array([-0.2, 0.0, 0.3], np.float32))
    moved = domain.step(np.array([0.05, 0.0, 0.0, 0.0]))
    assert 0.02 < moved[0] + 0.2 < 0.06
    np.testing.assert_allclose(domain.step(np.zeros(4)), moved, atol=1e-6)
    domain.reset(context, np.array([-0.2, 0.0, 0.3], np.float32))
    np.testing.assert_allclose(domain.step(np.array([5.0, 0.0, 0.0, 0.0])), moved, atol=1e-6)
    domain.reset(context, np.array([-0.2, 0.0, 0.3], np.float32))
    turned = domain.step(np.array([0.0, 0.0, 0.05, 0.05]))
    assert 0.03 < turned[2] - 0.3 < 0.15


def test_the_shape_stays_on_the_table(domain: InsertionDomain) -> None:
    context = encode_shape(ELL)
    domain.reset(context, np.array([0.25, 0.25, 0.0], np.float32))
    for _ in range(20):
        pose = domain.step(np.array([0.05, 0.05, 0.02, 0.0]))
        assert np.abs(cell_corners(ELL, pose)).max() <= TABLE_HALF + PENETRATION_TOLERANCE


def test_render_shows_the_shape_in_blue_and_the_wall_in_red(domain: InsertionDomain) -> None:
    context = encode_shape(ELL)
    pose = np.array([-0.2, 0.15, 0.0], np.float32)
    domain.reset(context, pose)
    image = domain.render()
    assert image.shape == (64, 64, 3) and image.dtype == np.uint8
    assert _blue(image).sum() == pytest.approx(len(ELL) * 16, rel=0.2)
    assert pure_colour(image, 0).sum() > 100
    rows, cols = np.nonzero(_blue(image))
    centre = domain.world_to_pixel(pose[:2])
    assert np.abs(np.array([rows.mean(), cols.mean()]) - centre).max() < 1.0


def test_context_image_is_the_same_shape_elsewhere_and_deterministic(domain: InsertionDomain) -> None:
    context = encode_shape(ELL)
    pose = np.array([-0.2, 0.15, 0.0], np.float32)
    domain.reset(context, pose)
    scene = domain.render()
    first, second = domain.render_context(), domain.render_context()
    np.testing.assert_array_equal(first, second)
    assert _blue(first).sum() == pytest.approx(_blue(scene).sum(), rel=0.25)
    assert not np.array_equal(first, scene)
    np.testing.assert_array_equal(domain.render(), scene)


@pytest.mark.parametrize("seed", range(12))
def test_hard_tasks_straddle_the_wall_and_easy_ones_do_not(domain: InsertionDomain, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for blocked in (True, False):
        context, start, goal = domain.sample_task(rng, blocked=blocked)
        cells = decode_shape(context)
        assert len(cells) in TEST_CELL_COUNTS
        for pose in (start, goal):
            assert pose.shape == (3,) and pose.dtype == np.float32
            assert domain.validate_state(context, pose) is None
        assert domain.is_blocked(context, start, goal) == blocked
        assert side_of_wall(cells, start) != 0 and side_of_wall(cells, goal) != 0
        if not blocked:
            assert mean_cell_distance(cells, start, goal) >= 0.2


def test_test_tasks_alternate_hard_and_easy_and_cycle_cell_counts(domain: InsertionDomain) -> None:
    for index in range(12):
        context, start, goal = domain.sample_test_task(np.random.default_rng(index), index)
        labels = domain.task_labels(context, start, goal)
        assert labels["difficulty"] == ("hard" if index % 2 == 0 else "easy")
        assert labels["cells"] == str(TEST_CELL_COUNTS[(index // 2) % 3])
        assert domain.context_warnings(context) == []
    assert "2 cells" in domain.context_warnings(encode_shape(np.array([[0, 0], [0, 1]])))[0]


def test_exploration_pushes_a_lined_up_shape_through_and_jiggles_the_rest(domain: InsertionDomain) -> None:
    context = encode_shape(BAR)
    domain.reset(context, np.array([0.2, 0.0, 0.0], np.float32))
    pushed = domain.sample_actions(np.random.default_rng(0), 50)
    assert pushed.shape == (50, 4) and pushed.dtype == np.float32
    assert np.all(pushed[:, 0] <= 0.0) and np.all(np.abs(pushed[:, 2:]) <= 0.05 / 3 + 1e-7)
    domain.reset(context, np.array([0.2, 0.0, np.pi / 2], np.float32))
    free = domain.sample_actions(np.random.default_rng(0), 200)
    assert np.all(np.abs(free) <= 0.05) and (free[:, 0] > 0).mean() == pytest.approx(0.5, abs=0.1)
    rng = np.random.default_rng(4)
    starts = [domain.sample_state(context, rng) for _ in range(200)]
    assert all(domain.validate_state(context, start) is None for start in starts)
    assert np.mean([fits_opening(BAR, start) for start in starts]) == pytest.approx(0.5, abs=0.1)


def test_sample_task_takes_a_cell_count(domain: InsertionDomain) -> None:
    for n in TEST_CELL_COUNTS:
        context, _, _ = domain.sample_task(np.random.default_rng(n), blocked=True, n_cells=n)
        assert len(decode_shape(context)) == n
    with pytest.raises(ValueError, match="test shapes have 3, 6, 11 cells, not 4"):
        domain.sample_task(np.random.default_rng(0), blocked=True, n_cells=4)


def test_success_measure_on_hand_made_poses() -> None:
    start = np.array([-0.2, 0.1, 0.0])
    assert mean_cell_distance(ELL, start, start) == 0.0
    assert mean_cell_distance(ELL, start, start + [0.06, 0.08, 0.0]) == pytest.approx(0.1)
    turned = mean_cell_distance(ELL, start, start + [0.0, 0.0, np.pi])
    centred = ELL - ELL.mean(axis=0)
    assert turned == pytest.approx(np.mean(2 * np.linalg.norm(centred, axis=1)) * CELL)
    assert mean_cell_distance(BAR, start, start + [0.0, 0.0, np.pi]) == pytest.approx(0.0, abs=1e-9)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]])
    assert mean_cell_distance(square, start, start + [0.0, 0.0, np.pi / 2]) == pytest.approx(0.0, abs=1e-9)


def test_domain_distance_uses_the_shape_last_reset(domain: InsertionDomain) -> None:
    domain.reset(encode_shape(ELL), np.array([-0.2, 0.0, 0.0], np.float32))
    goal = np.array([-0.2, 0.0, np.pi], np.float32)
    assert domain.distance(np.array([-0.2, 0.0, 0.0]), goal) == pytest.approx(
        mean_cell_distance(ELL, np.array([-0.2, 0.0, 0.0]), goal)
    )
    assert domain.distance(np.array([-0.2, 0.0, 0.0]), goal) > 0.05


def test_validation_rejects_poses_off_the_table_or_in_the_wall(domain: InsertionDomain) -> None:
    context = encode_shape(BAR)
    assert domain.validate_state(context, np.array([-0.2, 0.0, 0.0])) is None
    assert "overlaps the wall" in str(domain.validate_state(context, np.array([0.0, 0.2, 0.0])))
    assert "leaves the table" in str(domain.validate_state(context, np.array([-0.35, 0.0, 0.0])))
    assert "3 finite numbers" in str(domain.validate_state(context, np.array([0.0, np.nan, 0.0])))
    assert overlaps_wall(BAR, np.array([0.0, 0.2, 0.0]))
    assert not overlaps_wall(BAR, np.array([0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="overlaps the wall"):
        domain.reset(context, np.array([0.0, 0.2, 0.0], np.float32))


def test_json_round_trips(domain: InsertionDomain) -> None:
    context = encode_shape(ELL)
    pose = np.array([-0.25, 0.125, 1.5], np.float32)
    context_json, state_json = domain.context_to_json(context), domain.state_to_json(pose)
    assert context_json == {"cells": ELL.tolist()}
    assert state_json == {"pose": [-0.25, 0.125, 1.5]}
    assert all(type(value) is float for value in state_json["pose"])
    np.testing.assert_array_equal(domain.context_from_json(context_json), context)
    np.testing.assert_array_equal(domain.state_from_json(state_json), pose)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({}, "missing key 'cells'"),
        ({"cells": [[0, 0], [1]]}, "'cells' must be a list of \\[x, y\\] integer pairs"),
        ({"cells": [[0, 0], [0.5, 1]]}, "integer pairs"),
        ({"cells": "square"}, "integer pairs"),
        ({"cells": [[0, 0], [2, 0]]}, "not edge-connected"),
        ({"cells": [[0, 0], [1, 0], [0, 0]]}, "repeats a cell"),
        ({"cells": [[x, y] for x in range(3) for y in range(3)]}, "cannot pass the opening"),
    ],
)
def test_context_from_json_rejects_bad_shapes(
    domain: InsertionDomain, data: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        domain.context_from_json(data)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({}, "missing key 'pose'"),
        ({"pose": [0.1, 0.2]}, "3 finite numbers"),
        ({"pose": ["a", 0, 0]}, "3 numbers"),
        ({"pose": [0.1, float("inf"), 0.0]}, "3 finite numbers"),
    ],
)
def test_state_from_json_rejects_bad_poses(
    domain: InsertionDomain, data: dict[str, object], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        domain.state_from_json(data)
