"""The shape of an insertion frame turned in place, for negatives that differ from a frame only in how far
the shape is turned (a few steps turn it by a few hundredths of a radian, so no positive looks like them)."""

from __future__ import annotations

import cv2
import numpy as np

from stages.domains.insertion.scores import blue_mask, red_mask

TURNS = (90.0, 180.0, 270.0)
"""Degrees: quarter and half turns, which map the pixel grid onto itself."""


def turned_in_place(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """uint8 (N, h, w, 3) frames with the blue shape of each turned about its centre by a random quarter or
    half turn, painted over the table's colour where it was; frames without a shape are returned as they
    are."""
    out = images.copy()
    blue, red = blue_mask(images).astype(np.uint8), red_mask(images)
    grow = np.ones((3, 3), np.uint8)
    for i, image in enumerate(images):
        shape = cv2.dilate(blue[i], grow).astype(bool)
        if shape.any():
            out[i] = _turned(image, shape, red[i], float(rng.choice(TURNS)))
    return out


def _turned(image: np.ndarray, shape: np.ndarray, wall: np.ndarray, degrees: float) -> np.ndarray:
    rows, cols = np.nonzero(shape)
    matrix = cv2.getRotationMatrix2D((float(cols.mean()), float(rows.mean())), degrees, 1.0)
    height, width = shape.shape
    moved = cv2.warpAffine(image, matrix, (width, height), flags=cv2.INTER_NEAREST)
    moved_shape = cv2.warpAffine(shape.astype(np.uint8), matrix, (width, height), flags=cv2.INTER_NEAREST) > 0
    canvas = image.copy()
    canvas[shape] = np.median(image[~shape & ~wall], axis=0).astype(np.uint8)
    canvas[moved_shape] = moved[moved_shape]
    return canvas
