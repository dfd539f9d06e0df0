"""Frames of any source at the size the dataset artifact stores: RGB, square, IMAGE_SIZE pixels."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from artifacts.errors import HtmError
from stages.data.images import resize

IMAGE_SIZE = 64
"""Side in pixels of an imported dataset's frames (the size every htm domain records at)."""


def square(frames: np.ndarray) -> np.ndarray:
    """The centre square of uint8 (..., H, W, 3) frames (a camera's wide frame loses its sides)."""
    height, width = frames.shape[-3:-1]
    side = min(height, width)
    top, left = (height - side) // 2, (width - side) // 2
    return frames[..., top : top + side, left : left + side, :]


def stored_size(frames: np.ndarray, size: int = IMAGE_SIZE) -> np.ndarray:
    return resize(np.ascontiguousarray(square(frames)), size)


def read_picture(path: Path) -> np.ndarray:
    """An image file as uint8 (H, W, 3) RGB; one line naming the file where it is not a readable image."""
    raw = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if raw is None:
        raise HtmError(f"{path} is not a readable image; frames must be PNG or JPEG files")
    return cv2.cvtColor(raw, cv2.COLOR_BGR2RGB)


def write_picture(path: Path, image: np.ndarray) -> None:
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise HtmError(f"could not write {path}; check that its folder is writable")
