"""The block-wall stress split: each stratum's tasks have the geometry it names."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from stages.data.tasks import Task, held_out_task
from stages.domains.wall.domain import WallDomain
from stages.domains.wall.geometry import INFLATED_HALF, STATE_LIMIT, TABLE_HALF, WALL_HALF
from stages.domains.wall.stress import CORNER, CORRIDOR_X, NARROW_Y, STRATA, TASKS, stress_task
from stages.domains.wall.tasks import is_blocked

BLOCK_SIDE = 2 * (INFLATED_HALF[0] - WALL_HALF[0])


@pytest.fixture(scope="module")
def split(domain: WallDomain) -> list[Task]:
    return [held_out_task(domain, "stress", i) for i in range(TASKS)]


def _states(task: Task) -> tuple[np.ndarray, np.ndarray]:
    return task.start.astype(np.float64), task.goal.astype(np.float64)


def _of(split: list[Task], stratum: str) -> list[Task]:
    return [t for t in split if t.stratum == stratum]


def test_every_stratum_holds_ten_valid_labelled_tasks(domain: WallDomain, split: list[Task]) -> None:
    assert Counter(t.stratum for t in split) == {name: 10 for name in STRATA}
    for task in split:
        assert np.all(task.context >= [-0.5, -0.26]) and np.all(task.context <= [0.5, 0.26])
        for state in (task.start, task.goal):
            assert domain.validate_state(task.context, state) is None
        if task.stratum != "in_gap":
            assert is_blocked(task.context, task.start, task.goal)
        assert task.to_json(domain)["stratum"] == task.stratum


def test_split_is_reproducible_and_disjoint_from_the_test_split(
    domain: WallDomain, split: list[Task]
) -> None:
    again = held_out_task(domain, "stress", 7)
    assert np.array_equal(again.context, split[7].context) and np.array_equal(again.goal, split[7].goal)
    test_contexts = {tuple(held_out_task(domain, "test", i).context) for i in range(20)}
    assert not test_contexts & {tuple(t.context) for t in split}


def test_narrow_gap_walls_leave_one_way_barely_wider_than_the_block(split: list[Task]) -> None:
    for task in _of(split, "narrow_gap"):
        gap = TABLE_HALF - (abs(float(task.context[1])) + WALL_HALF[1])
        assert BLOCK_SIDE - 1e-6 <= gap <= BLOCK_SIDE + 0.06
        side = np.sign(task.context[1])
        assert all(side * s[1] >= side * task.context[1] for s in _states(task))


def test_edge_corridor_tasks_start_or_end_between_the_wall_and_the_table_edge(split: list[Task]) -> None:
    for task in _of(split, "edge_corridor"):
        x = float(task.context[0])
        assert abs(x) >= CORRIDOR_X
        inside = [s for s in _states(task) if np.sign(x) * (s[0] - x) >= INFLATED_HALF[0]]
        assert inside and all(abs(s[1] - task.context[1]) < INFLATED_HALF[1] for s in inside)


def test_wall_face_tasks_touch_a_long_face(split: list[Task]) -> None:
    for task in _of(split, "wall_face"):
        gaps = [abs(abs(s[0] - task.context[0]) - INFLATED_HALF[0]) for s in _states(task)]
        assert min(gaps) < 1e-5


def test_table_corner_tasks_start_or_end_in_a_corner(split: list[Task]) -> None:
    for task in _of(split, "table_corner"):
        assert any(np.all(np.abs(s) >= STATE_LIMIT - CORNER) for s in _states(task))


def test_in_gap_tasks_start_or_end_between_the_walls_end_and_the_table_edge(split: list[Task]) -> None:
    for task in _of(split, "in_gap"):
        context = task.context.astype(np.float64)
        assert abs(context[1]) >= NARROW_Y
        inside = [
            s
            for s in _states(task)
            if abs(s[0] - context[0]) <= INFLATED_HALF[0]
            and np.sign(context[1]) * (s[1] - context[1]) >= INFLATED_HALF[1]
        ]
        assert inside


def test_unknown_stratum_is_refused(domain: WallDomain) -> None:
    with pytest.raises(ValueError, match="unknown stratum 'maze'"):
        stress_task(domain, np.random.default_rng(0), "maze")
