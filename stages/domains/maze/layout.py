"""Maze layouts: 0/1 maps of square cells (1 a wall), their free space, and the split of layouts between
training and testing.

Cell (i, j) is row i from the top and column j from the left; its centre lies at
x = j + 0.5 - cols / 2, y = rows / 2 - (i + 0.5), as in Gymnasium-Robotics' `Maze.cell_rowcol_to_xy` with
its scaling of 1.
"""

from __future__ import annotations

import hashlib
from collections import deque

import numpy as np

GRID = 7
"""Side in cells of the training layouts, border walls included (a 5 x 5 interior)."""
INTERIOR_WALLS = (5, 11)
"""Range (low inclusive, high exclusive) of the number of interior wall cells of a random layout."""
TEST_SHARE = 5
"""One layout in TEST_SHARE, by the hash of its map, belongs to the held-out test split."""
MAX_TRIES = 10_000
WALL = 1

Cell = tuple[int, int]


def encode(maze_map: np.ndarray) -> np.ndarray:
    """A context vector: rows, columns, then the 0/1 map row by row (float32)."""
    rows, cols = maze_map.shape
    return np.concatenate([[rows, cols], maze_map.ravel()]).astype(np.float32)


def decode(context: np.ndarray) -> np.ndarray:
    """The int (rows, cols) map of a context vector."""
    rows, cols = int(context[0]), int(context[1])
    return np.asarray(context[2 : 2 + rows * cols]).reshape(rows, cols).astype(np.int64)


def free_cells(maze_map: np.ndarray) -> list[Cell]:
    return [(int(i), int(j)) for i, j in zip(*np.nonzero(maze_map != WALL), strict=True)]


def path_lengths(maze_map: np.ndarray, source: Cell) -> dict[Cell, int]:
    """Shortest path length in cell steps (4-neighbours through free cells) from `source` to every cell
    reachable from it."""
    rows, cols = maze_map.shape
    lengths = {source: 0}
    queue = deque([source])
    while queue:
        i, j = queue.popleft()
        for ni, nj in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            inside = 0 <= ni < rows and 0 <= nj < cols
            if inside and maze_map[ni, nj] != WALL and (ni, nj) not in lengths:
                lengths[(ni, nj)] = lengths[(i, j)] + 1
                queue.append((ni, nj))
    return lengths


def is_connected(maze_map: np.ndarray) -> bool:
    """Whether the free cells are one 4-connected region (False when there are none)."""
    cells = free_cells(maze_map)
    return bool(cells) and len(path_lengths(maze_map, cells[0])) == len(cells)


def is_test_layout(maze_map: np.ndarray) -> bool:
    """Whether a layout belongs to the held-out test split (decided by the hash of its map alone)."""
    digest = hashlib.sha256(np.ascontiguousarray(maze_map, np.uint8).tobytes()).digest()
    return digest[0] % TEST_SHARE == 0


def random_layout(rng: np.random.Generator) -> np.ndarray:
    """A GRID x GRID map with border walls and a random number of interior walls, its free space connected."""
    for _ in range(MAX_TRIES):
        maze_map = np.ones((GRID, GRID), np.int64)
        interior = np.zeros((GRID - 2) ** 2, np.int64)
        walls = int(rng.integers(*INTERIOR_WALLS))
        interior[rng.choice(interior.size, size=walls, replace=False)] = WALL
        maze_map[1:-1, 1:-1] = interior.reshape(GRID - 2, GRID - 2)
        if is_connected(maze_map):
            return maze_map
    raise RuntimeError(f"no connected layout found in {MAX_TRIES} tries")


def split_layout(rng: np.random.Generator, test: bool) -> np.ndarray:
    """A random layout of the test split (`test`) or of the training split."""
    for _ in range(MAX_TRIES):
        maze_map = random_layout(rng)
        if is_test_layout(maze_map) == test:
            return maze_map
    raise RuntimeError(f"no {'test' if test else 'training'} layout found in {MAX_TRIES} tries")


def cell_centre(maze_map: np.ndarray, cell: Cell) -> np.ndarray:
    rows, cols = maze_map.shape
    return np.array([cell[1] + 0.5 - cols / 2, rows / 2 - (cell[0] + 0.5)])


def cell_of(maze_map: np.ndarray, xy: np.ndarray) -> Cell | None:
    """The cell holding the point, or None outside the map."""
    rows, cols = maze_map.shape
    i, j = int(np.floor(rows / 2 - xy[1])), int(np.floor(xy[0] + cols / 2))
    return (i, j) if 0 <= i < rows and 0 <= j < cols else None


def wall_clearance(maze_map: np.ndarray, xy: np.ndarray) -> float:
    """Distance from the point to the nearest wall cell (0 inside one; inf without walls)."""
    centres = np.array([cell_centre(maze_map, (int(i), int(j))) for i, j in np.argwhere(maze_map == WALL)])
    if len(centres) == 0:
        return float("inf")
    gaps = np.maximum(np.abs(np.asarray(xy, np.float64) - centres) - 0.5, 0.0)
    return float(np.min(np.hypot(gaps[:, 0], gaps[:, 1])))


def segment_blocked(maze_map: np.ndarray, start: np.ndarray, end: np.ndarray, spacing: float = 0.02) -> bool:
    """Whether the straight segment between two points passes through a wall cell."""
    start, end = np.asarray(start, np.float64), np.asarray(end, np.float64)
    count = max(2, int(np.ceil(np.linalg.norm(end - start) / spacing)) + 1)
    for t in np.linspace(0.0, 1.0, count):
        cell = cell_of(maze_map, start + t * (end - start))
        if cell is None or maze_map[cell] == WALL:
            return True
    return False
