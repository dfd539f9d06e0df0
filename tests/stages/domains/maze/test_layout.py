from __future__ import annotations

import numpy as np

from stages.core import seeds
from stages.core.seeds import context_rng
from stages.domains.maze.layout import (
    GRID,
    INTERIOR_WALLS,
    cell_centre,
    cell_of,
    decode,
    encode,
    is_connected,
    is_test_layout,
    random_layout,
    segment_blocked,
    split_layout,
)
from stages.domains.maze.tasks import sample_task


def test_random_layouts_have_border_walls_and_connected_free_space() -> None:
    for index in range(50):
        maze_map = random_layout(context_rng(0, index))
        assert maze_map.shape == (GRID, GRID)
        assert np.all(maze_map[[0, -1]] == 1) and np.all(maze_map[:, [0, -1]] == 1)
        assert INTERIOR_WALLS[0] <= maze_map[1:-1, 1:-1].sum() < INTERIOR_WALLS[1]
        assert is_connected(maze_map)


def test_layouts_are_seeded() -> None:
    first = [random_layout(context_rng(3, i)) for i in range(5)]
    again = [random_layout(context_rng(3, i)) for i in range(5)]
    other = [random_layout(context_rng(4, i)) for i in range(5)]
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not all(np.array_equal(a, b) for a, b in zip(first, other, strict=True))


def test_training_and_test_layouts_are_disjoint() -> None:
    train = {
        split_layout(context_rng(seed, i), test=False).tobytes() for seed in range(3) for i in range(100)
    }
    test = {decode(sample_task(seeds.test_task_rng(i), blocked=i % 2 == 0)[0]).tobytes() for i in range(40)}
    assert len(train) > 250 and len(test) == 40
    assert not train & test
    assert not any(is_test_layout(np.frombuffer(b, np.int64).reshape(GRID, GRID)) for b in train)


def test_connectivity_sees_a_split_maze() -> None:
    maze_map = np.ones((3, 5), np.int64)
    maze_map[1, 1] = maze_map[1, 3] = 0
    assert not is_connected(maze_map)
    maze_map[1, 2] = 0
    assert is_connected(maze_map)
    assert not is_connected(np.ones((3, 3), np.int64))


def test_cells_and_coordinates_agree_with_pointmaze() -> None:
    from gymnasium_robotics.envs.maze.maze_v4 import Maze

    maze_map = random_layout(context_rng(0, 0))
    theirs = Maze(maze_map.tolist(), maze_size_scaling=1.0, maze_height=0.4)
    for cell in [(1, 1), (2, 5), (5, 3)]:
        assert np.allclose(cell_centre(maze_map, cell), theirs.cell_rowcol_to_xy(np.array(cell)))
        assert cell_of(maze_map, cell_centre(maze_map, cell) + 0.3) == cell
    assert np.array_equal(decode(encode(maze_map)), maze_map)


def test_a_segment_through_a_wall_cell_is_blocked() -> None:
    maze_map = np.ones((3, 5), np.int64)
    maze_map[1, [1, 3]] = 0
    left, right = cell_centre(maze_map, (1, 1)), cell_centre(maze_map, (1, 3))
    assert segment_blocked(maze_map, left, right)
    maze_map[1, 2] = 0
    assert not segment_blocked(maze_map, left, right)
