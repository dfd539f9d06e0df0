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
