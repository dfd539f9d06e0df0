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
    for i, image in enumerate(images):
        shape = cv2.dilate(blue_mask(image).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        if not shape.any():
            continue
        out[i] = _turned(image, shape, float(rng.choice(TURNS)))
    return out


def _turned(image: np.ndarray, shape: np.ndarray, degrees: float) -> np.ndarray:
    rows, cols = np.nonzero(shape)
    matrix = cv2.getRotationMatrix2D((float(cols.mean()), float(rows.mean())), degrees, 1.0)
    height, width = shape.shape
    moved = cv2.warpAffine(image, matrix, (width, height), flags=cv2.INTER_NEAREST)
    moved_shape = cv2.warpAffine(shape.astype(np.uint8), matrix, (width, height), flags=cv2.INTER_NEAREST)
    table = np.median(image[~shape & ~red_mask(image)], axis=0).astype(np.uint8)
    canvas = image.copy()
    canvas[shape] = table
    canvas[moved_shape.astype(bool)] = moved[moved_shape.astype(bool)]
    return canvas
