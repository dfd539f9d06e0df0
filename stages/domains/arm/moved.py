"""Arm frames with the block moved and the arm left as it is, for negatives that differ from a frame only in
where the block lies: a block lying free is put into the hand or elsewhere on the table, a held block is left
lying elsewhere. No positive looks like them, since the block moves only while held. Also frames with the
gripper moved and the block left where it is, for the energy model's sensitivity to the hand."""

from __future__ import annotations

import numpy as np

from stages.domains.arm.geometry import WORKSPACE_HIGH, WORKSPACE_LOW, block_blocked
from stages.domains.arm.scene import BLOCK_HALF
from stages.domains.arm.scores import Sighting, blue_mask, green_mask, sighting, table_to_pixel
from stages.domains.moved_pixels import moved_region, shifted_far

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
            out[i] = moved_region(image, blocks[i], grippers[i], target)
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


def hand_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """uint8 (N, h, w, 3) frames with the blue gripper moved a quarter of the image or more, the block left
    as it is; frames without the gripper are returned as they are."""
    return shifted_far(images, blue_mask, rng, front=green_mask)
