"""The insertion scene's fixed layout and exact overlap tests between a posed shape and the wall.

The table is 0.8 x 0.8, centred at the origin and seen from above. The wall runs across it along x = 0,
one cell thick, with one opening of 2.8 cells centred at y = 0. A pose is (x, y, yaw) of the shape's
centroid; cell i sits at ``pose.xy + R(yaw) @ (cells[i] - centroid) * CELL``.
"""

from __future__ import annotations

import numpy as np

from stages.domains.insertion.shapes import OPENING_CELLS, centred

TABLE_HALF = 0.4
CELL = 0.05
"""Side of one square cell (4 pixels of a 64 x 64 observation)."""
WALL_HALF_THICKNESS = CELL / 2
OPENING = OPENING_CELLS * CELL
WALL_SEGMENT_HALF_LENGTH = (TABLE_HALF - OPENING / 2) / 2
WALL_SEGMENTS = (
    (
        np.array([0.0, OPENING / 2 + WALL_SEGMENT_HALF_LENGTH]),
        np.array([WALL_HALF_THICKNESS, WALL_SEGMENT_HALF_LENGTH]),
    ),
    (
        np.array([0.0, -OPENING / 2 - WALL_SEGMENT_HALF_LENGTH]),
        np.array([WALL_HALF_THICKNESS, WALL_SEGMENT_HALF_LENGTH]),
    ),
)
"""(centre, half size) of the two wall boxes either side of the opening."""
SQUARE_CORNERS = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])


def rotation(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def cell_centres(cells: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World (x, y) of every cell's centre, (n, 2)."""
    pose = np.asarray(pose, np.float64)
    return pose[:2] + centred(cells) * CELL @ rotation(float(pose[2])).T


def cell_corners(cells: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """World (x, y) of the four corners of every cell, (n, 4, 2)."""
    turn = rotation(float(np.asarray(pose)[2]))
    return cell_centres(cells, pose)[:, None, :] + (SQUARE_CORNERS * CELL) @ turn.T


def on_table(cells: np.ndarray, pose: np.ndarray) -> bool:
    return bool(np.all(np.abs(cell_corners(cells, pose)) <= TABLE_HALF))


def _square_overlaps_box(corners: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    """Separating-axis test between one convex quadrilateral and an axis-aligned box (open sets)."""
    box = centre + SQUARE_CORNERS * 2 * half
    edges = [corners[1] - corners[0], corners[3] - corners[0]]
    axes = [np.array([1.0, 0.0]), np.array([0.0, 1.0]), *(edge / np.linalg.norm(edge) for edge in edges)]
    for axis in axes:
        a, b = corners @ axis, box @ axis
        if a.max() <= b.min() or b.max() <= a.min():
            return False
    return True


def overlaps_wall(cells: np.ndarray, pose: np.ndarray) -> bool:
    """Whether any cell of the posed shape overlaps a wall segment."""
    return any(
        _square_overlaps_box(square, centre, half)
        for square in cell_corners(cells, pose)
        for centre, half in WALL_SEGMENTS
    )


def side_of_wall(cells: np.ndarray, pose: np.ndarray) -> int:
    """-1 when every cell lies left of the wall, +1 when every cell lies right of it, 0 when it straddles."""
    xs = cell_corners(cells, pose)[..., 0]
    if np.all(xs <= -WALL_HALF_THICKNESS):
        return -1
    if np.all(xs >= WALL_HALF_THICKNESS):
        return 1
    return 0
