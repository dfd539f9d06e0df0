"""Block-wall geometry: table, block and wall sizes, and exact overlap tests."""

from __future__ import annotations

import numpy as np

TABLE_HALF = 0.8
BLOCK_HALF = 0.12
WALL_HALF = np.array([0.06, 0.3])
STATE_LIMIT = TABLE_HALF - BLOCK_HALF
CONTEXT_LOW = np.array([-0.5, -0.26])
CONTEXT_HIGH = np.array([0.5, 0.26])
INFLATED_HALF = WALL_HALF + BLOCK_HALF
FACE_GAP = 1e-6
"""Distance kept between the block and a wall face it is stopped at, so float32 rounding cannot enter it."""
MAX_TRIES = 10_000


def overlaps(context: np.ndarray, state: np.ndarray) -> bool:
    """Whether the block at ``state`` overlaps the wall centred at ``context`` (open boxes)."""
    gap = np.abs(np.asarray(state, np.float64) - np.asarray(context, np.float64))
    return bool(np.all(gap < INFLATED_HALF))


def segment_hits_box(start: np.ndarray, end: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    """Whether the segment from ``start`` to ``end`` passes through the open axis-aligned box."""
    low, high = 0.0, 1.0
    delta = end - start
    for axis in range(2):
        lo_face = centre[axis] - half[axis] - start[axis]
        hi_face = centre[axis] + half[axis] - start[axis]
        if delta[axis] == 0.0:
            if not lo_face < 0.0 < hi_face:
                return False
            continue
        t0, t1 = sorted((lo_face / delta[axis], hi_face / delta[axis]))
        low, high = max(low, t0), min(high, t1)
    return low < high
