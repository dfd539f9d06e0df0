"""Arm frames with the block moved and the arm left as it is, for negatives that differ from a frame only in
where the block lies: a block lying free is put into the hand or elsewhere on the table, a held block is left
lying elsewhere. No positive looks like them, since the block moves only while held."""

from __future__ import annotations

import cv2
import numpy as np

from stages.domains.arm.geometry import WORKSPACE_HIGH, WORKSPACE_LOW, block_blocked
from stages.domains.arm.scene import BLOCK_HALF
from stages.domains.arm.scores import Sighting, blue_mask, green_mask, sighting, table_to_pixel

INTO_HAND = 0.5
"""Share of free blocks put into the hand (the others are put down at random)."""
MIN_SHIFT_M = 0.1
"""A block put down at random lands at least this far from where it was and from the hand."""


def block_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """uint8 (N, h, w, 3) frames with the green block moved (see the module); frames that do not show both
    the block and the gripper are returned as they are."""
    out = images.copy()
    blocks, grippers = green_mask(images), blue_mask(images)
    for i, image in enumerate(images):
        target = _new_block_pixel(sighting(blocks[i], grippers[i]), rng)
        if target is not None:
            out[i] = _moved(image, blocks[i], grippers[i], target)
    return out


def _new_block_pixel(seen: Sighting, rng: np.random.Generator) -> np.ndarray | None:
    """Float (row, col) to move the block's centre to; None when the block or the hand is not seen."""
    if seen.block is None or seen.hand is None:
        return None
    size = seen.size
    if not seen.held and rng.random() < INTO_HAND:
        return table_to_pixel(seen.hand, size, BLOCK_HALF)
    while True:
        xy = rng.uniform(WORKSPACE_LOW, WORKSPACE_HIGH)
        far = min(np.hypot(*(xy - seen.block)), np.hypot(*(xy - seen.hand))) > MIN_SHIFT_M
        if far and not block_blocked(xy):
            return table_to_pixel(xy, size, BLOCK_HALF)


def _moved(image: np.ndarray, block: np.ndarray, gripper: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The block's pixels filled in from around them and drawn again at `target`, behind the gripper."""
    rows, cols = np.nonzero(block)
    shift = np.round(target - np.array([rows.mean(), cols.mean()])).astype(int)
    grown = cv2.dilate(block.astype(np.uint8), np.ones((3, 3), np.uint8)) & ~gripper
    canvas = cv2.inpaint(image, grown, 2, cv2.INPAINT_TELEA)
    new_rows, new_cols = rows + shift[0], cols + shift[1]
    keep = (new_rows >= 0) & (new_rows < image.shape[0]) & (new_cols >= 0) & (new_cols < image.shape[1])
    keep[keep] = ~gripper[new_rows[keep], new_cols[keep]]
    canvas[new_rows[keep], new_cols[keep]] = image[rows[keep], cols[keep]]
    return canvas
