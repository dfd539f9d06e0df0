"""Frames with one region of pixels (an agent, an object) moved elsewhere and the scene filled in where it
was: copies of a frame that differ from it only in where that region lies."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

from stages.domains.segmentation import green_mask

MIN_SHIFT = 0.25
"""A region moved by `shifted_far` moves by at least this fraction of the image's side."""

Masks = Callable[[np.ndarray], np.ndarray]
"""uint8 (N, h, w, 3) frames -> bool (N, h, w) masks of the region to move."""


def moved_region(image: np.ndarray, region: np.ndarray, front: np.ndarray, target: np.ndarray) -> np.ndarray:
    """uint8 (h, w, 3): the `region`'s pixels filled in from around them and drawn again with their centre at
    float (row, col) `target`, behind the pixels of `front` (which stay as they are)."""
    rows, cols = np.nonzero(region)
    shift = np.round(target - np.array([rows.mean(), cols.mean()])).astype(int)
    grown = cv2.dilate(region.astype(np.uint8), np.ones((3, 3), np.uint8)) & ~front
    canvas = cv2.inpaint(image, grown.astype(np.uint8), 2, cv2.INPAINT_TELEA)
    new_rows, new_cols = rows + shift[0], cols + shift[1]
    keep = (new_rows >= 0) & (new_rows < image.shape[0]) & (new_cols >= 0) & (new_cols < image.shape[1])
    keep[keep] = ~front[new_rows[keep], new_cols[keep]]
    canvas[new_rows[keep], new_cols[keep]] = image[rows[keep], cols[keep]]
    return canvas


def far_target(region: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A float (row, col) for the region's centre at least `MIN_SHIFT` of the side from where it is, with the
    region's bounding box inside the image."""
    rows, cols = np.nonzero(region)
    side = region.shape[0]
    centre = np.array([rows.mean(), cols.mean()])
    low = centre - np.array([rows.min(), cols.min()])
    high = side - 1 - (np.array([rows.max(), cols.max()]) - centre)
    for _ in range(100):
        target = rng.uniform(low, high)
        if np.hypot(*(target - centre)) >= MIN_SHIFT * side:
            return target
    return np.where(centre < side / 2, high, low)


def shifted_far(
    images: np.ndarray, masks: Masks, rng: np.random.Generator, front: Masks | None = None
) -> np.ndarray:
    """uint8 (N, h, w, 3) frames with the region `masks` finds moved by at least `MIN_SHIFT` of the side,
    behind what `front` finds (nothing when None); frames without the region are returned as they are."""
    out = images.copy()
    regions = masks(images)
    fronts = np.zeros(regions.shape, bool) if front is None else front(images) & ~regions
    for i, image in enumerate(images):
        if regions[i].any():
            out[i] = moved_region(image, regions[i], fronts[i], far_target(regions[i], rng))
    return out


def green_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Frames with the green block (block-wall's and the obstacle domain's agent) moved far, as
    `shifted_far`."""
    return shifted_far(images, green_mask, rng)
