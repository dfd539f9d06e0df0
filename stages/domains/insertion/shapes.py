"""Polyomino agents: shapes laid down by a random walk, and the rule that decides which can pass the opening.

A shape is an integer array (n, 2) of grid offsets in the order the cells were laid down; its first, middle
(index n // 2) and last cells are where the actions act.

The passability rule: the opening is ``OPENING_CELLS`` = 2.8 cell sides wide and the wall one cell thick.
A shape is passable when its bounding box (in its laid-down orientation) is at most ``MAX_WIDTH_CELLS`` = 2
cells on its short side, and at most ``MAX_LENGTH_CELLS`` = 7 on its long side. Turned so that its short side
lies along the wall, such a shape slides straight through with 0.8 of a cell of play, and a 7-cell length
(0.35) still fits between the wall and the table's edge (0.375) to line up there. A shape 3 or more cells
wide in both grid orientations cannot pass at a grid orientation, and is rejected. At a random orientation,
about 80% of the training shapes are too wide for the opening and must turn first (`needs_turning`).
"""

from __future__ import annotations

import numpy as np

OPENING_CELLS = 2.8
MAX_WIDTH_CELLS = 2
MAX_LENGTH_CELLS = 7
TRAIN_CELL_COUNTS = (4, 5, 7, 8, 9, 10)
"""Cell counts of training shapes: 4 to 10, with every 6-cell shape held out."""
TEST_CELL_COUNTS = (3, 6, 11)
MAX_CELLS = max(*TRAIN_CELL_COUNTS, *TEST_CELL_COUNTS)
MAX_WALK_TRIES = 100_000
STEPS = np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])


def random_walk(n_cells: int, rng: np.random.Generator) -> np.ndarray:
    """A random walk on the grid from (0, 0), keeping each cell the first time the walk enters it."""
    cells = [(0, 0)]
    seen = {(0, 0)}
    here = (0, 0)
    while len(cells) < n_cells:
        dx, dy = STEPS[rng.integers(4)]
        here = (here[0] + int(dx), here[1] + int(dy))
        if here not in seen:
            seen.add(here)
            cells.append(here)
    return np.array(cells, dtype=np.int64)


def sample_shape(n_cells: int, rng: np.random.Generator) -> np.ndarray:
    """A passable shape of `n_cells` cells: random walks are drawn until one passes the rule."""
    for _ in range(MAX_WALK_TRIES):
        cells = random_walk(n_cells, rng)
        if shape_problem(cells) is None:
            return cells
    raise RuntimeError(f"no passable {n_cells}-cell shape in {MAX_WALK_TRIES} random walks")


def extent(cells: np.ndarray) -> tuple[int, int]:
    """Bounding-box size in cells, (short side, long side)."""
    size = np.asarray(cells).max(axis=0) - np.asarray(cells).min(axis=0) + 1
    return int(size.min()), int(size.max())


def is_connected(cells: np.ndarray) -> bool:
    """Whether the cells form one edge-connected piece."""
    remaining = {tuple(int(v) for v in cell) for cell in cells}
    if not remaining:
        return False
    frontier = [remaining.pop()]
    while frontier:
        x, y = frontier.pop()
        for dx, dy in STEPS:
            neighbour = (x + int(dx), y + int(dy))
            if neighbour in remaining:
                remaining.remove(neighbour)
                frontier.append(neighbour)
    return not remaining


def is_passable(cells: np.ndarray) -> bool:
    short, long = extent(cells)
    return short <= MAX_WIDTH_CELLS and long <= MAX_LENGTH_CELLS


def shape_problem(cells: np.ndarray) -> str | None:
    """Why `cells` is not a valid agent (one line), or None."""
    cells = np.asarray(cells)
    if cells.ndim != 2 or cells.shape[1] != 2 or len(cells) == 0:
        return "'cells' must be a non-empty list of [x, y] integer pairs"
    if len(cells) > MAX_CELLS:
        return f"the shape has {len(cells)} cells; at most {MAX_CELLS} are supported"
    if len({tuple(int(v) for v in cell) for cell in cells}) < len(cells):
        return "the shape repeats a cell; list each cell once"
    if not is_connected(cells):
        return "the shape is not edge-connected; every cell must share a side with another"
    if not is_passable(cells):
        short, long = extent(cells)
        return (
            f"the shape ({short} x {long} cells) cannot pass the opening: it must be at most "
            f"{MAX_WIDTH_CELLS} cells wide and {MAX_LENGTH_CELLS} long"
        )
    return None


def centred(cells: np.ndarray) -> np.ndarray:
    """Cell centres relative to the shape's centroid, in cell units (float)."""
    cells = np.asarray(cells, np.float64)
    return cells - cells.mean(axis=0)


def symmetries(cells: np.ndarray) -> list[np.ndarray]:
    """Permutations p (one per quarter turn that maps the shape onto itself) with turned[i] == cells[p[i]].

    The identity comes first. A picture cannot tell such turns apart, so distances match cells through them.
    """
    offsets = centred(cells)
    keys = {tuple(np.round(offset * 2).astype(int)): i for i, offset in enumerate(offsets)}
    found = []
    for quarter in range(4):
        angle = quarter * np.pi / 2
        turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        turned = np.round(offsets @ turn.T * 2).astype(int)
        permutation = [keys.get(tuple(point)) for point in turned]
        if all(index is not None for index in permutation):
            found.append(np.array(permutation, dtype=np.int64))
    return found


def width_at(cells: np.ndarray, yaw: float) -> float:
    """Extent across the passage (along y, in cells) of the shape's squares turned by `yaw`."""
    offsets = centred(cells)
    corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    points = (offsets[:, None, :] + corners[None]).reshape(-1, 2)
    ys = np.sin(yaw) * points[:, 0] + np.cos(yaw) * points[:, 1]
    return float(ys.max() - ys.min())


def needs_turning(cells: np.ndarray, yaw: float) -> bool:
    """Whether the shape at `yaw` is too wide for the opening, so that a straight push cannot pass it."""
    return width_at(cells, yaw) >= OPENING_CELLS
