from __future__ import annotations

import numpy as np

from stages.core import seeds
from stages.domains.maze.domain import MazeDomain
from stages.domains.maze.layout import cell_of, decode, path_lengths
from stages.domains.maze.tasks import MIN_PATH_CELLS, OPEN_EVERY


def test_test_tasks_are_far_apart_at_rest_and_mostly_blocked(domain: MazeDomain) -> None:
    labels = []
    for index in range(24):
        context, start, goal = domain.sample_test_task(seeds.test_task_rng(index), index)
        maze_map = decode(context)
        source, target = cell_of(maze_map, start[:2]), cell_of(maze_map, goal[:2])
        assert source is not None and target is not None
        assert path_lengths(maze_map, source)[target] >= MIN_PATH_CELLS
        assert np.all(start[2:] == 0) and np.all(goal[2:] == 0)
        assert domain.validate_state(context, start) is None and domain.validate_state(context, goal) is None
        blocked = domain.task_labels(context, start, goal)["blocked"]
        assert blocked is (index % OPEN_EVERY != OPEN_EVERY - 1)
        labels.append(blocked)
    assert sum(labels) == 18
