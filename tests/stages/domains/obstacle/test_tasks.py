"""Obstacle tasks: detour labels, the held-out test split, and its disjointness from training contexts."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from stages.core.seeds import context_rng
from stages.data.tasks import held_out_task
from stages.domains import make_domain
from stages.domains.obstacle import geometry as geo
from stages.domains.obstacle.tasks import MIN_TASK_DISTANCE, task_labels
from tests.helpers import U_OPEN_LEFT


@pytest.mark.parametrize(
    ("start", "goal", "labels"),
    [
        ((0.0, 0.0), (1.0, 0.0), {"blocked": True, "detour": "leave_pocket"}),
        ((1.0, 0.0), (0.0, 0.0), {"blocked": True, "detour": "enter_pocket"}),
        ((-1.0, 0.0), (1.0, 0.0), {"blocked": True, "detour": "far_end"}),
        ((1.0, 0.0), (-1.0, 0.0), {"blocked": True, "detour": "around"}),
        ((-1.0, 1.0), (1.0, 1.0), {"blocked": False, "detour": "none"}),
    ],
)
def test_labels_of_tasks_around_a_u(start: tuple, goal: tuple, labels: dict) -> None:
    assert task_labels(U_OPEN_LEFT, np.array(start), np.array(goal)) == labels


@pytest.fixture(scope="module")
def test_tasks() -> list:
    domain = make_domain("obstacle")
    tasks = [held_out_task(domain, "test", i) for i in range(20)]
    domain.close()
    return tasks


def test_held_out_tasks_are_valid_far_apart_and_mostly_blocked(test_tasks: list) -> None:
    domain = make_domain("obstacle")
    labels = [domain.task_labels(t.context, t.start, t.goal) for t in test_tasks]
    for task in test_tasks:
        assert domain.validate_state(task.context, task.start) is None
        assert domain.validate_state(task.context, task.goal) is None
        assert domain.distance(task.start, task.goal) >= MIN_TASK_DISTANCE
        assert geo.in_training_range(task.context)
    domain.close()
    detours = Counter(str(label["detour"]) for label in labels)
    assert sum(bool(label["blocked"]) for label in labels) >= 10
    assert detours["leave_pocket"] + detours["far_end"] >= 5
    assert labels[0]["detour"] == "leave_pocket" and labels[4]["detour"] == "far_end"


def test_test_contexts_never_occur_in_training(test_tasks: list) -> None:
    """Against every context of the paper-sized collection (400 contexts) for seeds 0, 1 and 2."""
    domain = make_domain("obstacle")
    training = np.stack([domain.sample_context(context_rng(s, i)) for s in range(3) for i in range(400)])
    domain.close()
    for task in test_tasks:
        assert np.abs(training - task.context).max(axis=1).min() > 1e-3
