"""Maze tasks: a held-out layout with start and goal in free cells at least MIN_PATH_CELLS apart by the
shortest way through the maze, most with the straight line between them through a wall."""

from __future__ import annotations

import numpy as np

from stages.domains.maze.layout import (
    MAX_TRIES,
    Cell,
    cell_centre,
    decode,
    encode,
    free_cells,
    path_lengths,
    segment_blocked,
    split_layout,
)

MIN_PATH_CELLS = 4
"""Least number of cell steps between the start's and the goal's cells along the shortest way."""
POSITION_NOISE = 0.25
"""Start and goal lie uniformly within this distance (per axis) of their cells' centres, as PointMaze
places its own resets and goals."""
OPEN_EVERY = 4
"""Every OPEN_EVERY-th test task (indices 3, 7, ...) has a clear straight line; the others are blocked."""

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]


def is_blocked(context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
    """Whether the straight line between the ball's start and goal positions passes through a wall."""
    return segment_blocked(decode(context), np.asarray(start)[:2], np.asarray(goal)[:2])


def far_pairs(maze_map: np.ndarray) -> list[tuple[Cell, Cell]]:
    """Every ordered pair of free cells at least MIN_PATH_CELLS apart by the shortest way."""
    return [
        (source, target)
        for source in free_cells(maze_map)
        for target, length in path_lengths(maze_map, source).items()
        if length >= MIN_PATH_CELLS
    ]


def near_centre(maze_map: np.ndarray, cell: Cell, rng: np.random.Generator) -> np.ndarray:
    """A ball at rest near the centre of `cell`: (x, y, 0, 0)."""
    xy = cell_centre(maze_map, cell) + rng.uniform(-POSITION_NOISE, POSITION_NOISE, size=2)
    return np.array([*xy, 0.0, 0.0], np.float32)


def sample_task(rng: np.random.Generator, blocked: bool) -> Triple:
    """A test layout with a start and a goal far apart, the straight line between them blocked or clear."""
    for _ in range(MAX_TRIES):
        maze_map = split_layout(rng, test=True)
        pairs = far_pairs(maze_map)
        if not pairs:
            continue
        source, target = pairs[int(rng.integers(len(pairs)))]
        context = encode(maze_map)
        start, goal = near_centre(maze_map, source, rng), near_centre(maze_map, target, rng)
        if is_blocked(context, start, goal) == blocked:
            return context, start, goal
    raise RuntimeError(f"no {'blocked' if blocked else 'open'} maze task found in {MAX_TRIES} tries")
