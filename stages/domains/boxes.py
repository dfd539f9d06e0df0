"""Axis-aligned boxes in the table plane, shared by the domains whose walls are such boxes."""

from __future__ import annotations

import numpy as np


def segment_hits_box(start: np.ndarray, end: np.ndarray, centre: np.ndarray, half: np.ndarray) -> bool:
    """Whether the segment from ``start`` to ``end`` passes through the open axis-aligned box."""
    start, end = np.asarray(start, np.float64), np.asarray(end, np.float64)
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
