"""Image files in and out: loading user images, resizing, PNG strips and videos of plans."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from artifacts.errors import HtmError
from stages.core import progress


def load_image(path: Path, size: int, role: str, allow_stretch: bool = False) -> np.ndarray:
    """An RGB uint8 (size, size, 3) image from a file, converted and resized with a warning if needed.

    A non-square image is refused unless `allow_stretch`: squeezing it into a square distorts the scene.
    """
    if not path.is_file():
        raise HtmError(f"{role} image {path} does not exist; check the path")
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if raw is None or raw.size == 0:
        raise HtmError(f"{role} image {path} is not a readable image; pass a PNG or JPEG file")
    height, width = raw.shape[:2]
    if height != width and not allow_stretch:
        raise HtmError(
            f"{role} image {path} is {width}x{height}, not square; crop it to a square "
            "or pass --allow-stretch to resize it anyway"
        )
    rgb = _to_rgb(raw, path, role)
    if rgb.shape[:2] != (size, size):
        progress.warn(f"{role} image {path}: resized from {width}x{height} to {size}x{size}")
        rgb = resize(rgb, size)
    return rgb


def _to_rgb(raw: np.ndarray, path: Path, role: str) -> np.ndarray:
    if raw.dtype != np.uint8:
        progress.warn(f"{role} image {path}: {raw.dtype} pixels scaled to 8 bits")
        raw = cv2.convertScaleAbs(raw, alpha=255.0 / _full_scale(raw))
    if raw.ndim == 2 or raw.shape[2] == 1:
        progress.warn(f"{role} image {path}: grey expanded to RGB")
        return cv2.cvtColor(raw, cv2.COLOR_GRAY2RGB)
    if raw.shape[2] == 4:
        progress.warn(f"{role} image {path}: alpha channel dropped")
        return cv2.cvtColor(raw, cv2.COLOR_BGRA2RGB)
    return cv2.cvtColor(raw, cv2.COLOR_BGR2RGB)


def _full_scale(raw: np.ndarray) -> float:
    """The pixel value that means full intensity: the type's maximum, or 1 (else the maximum) for floats."""
    if raw.dtype.kind in "ui":
        return float(np.iinfo(raw.dtype).max)
    peak = float(np.nanmax(raw)) if raw.size else 1.0
    return 1.0 if peak <= 1.0 else peak


def save_png(path: Path, image: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise HtmError(f"could not write {path}; check that its folder is writable")


def resize(images: np.ndarray, size: int) -> np.ndarray:
    """Resize uint8 (..., H, W, 3) images to (size, size) with area averaging (or nearest when enlarging)."""
    if images.shape[-3:-1] == (size, size):
        return images
    flat = images.reshape(-1, *images.shape[-3:])
    shrink = size < images.shape[-2]
    method = cv2.INTER_AREA if shrink else cv2.INTER_NEAREST
    out = np.stack([cv2.resize(img, (size, size), interpolation=method) for img in flat])
    return out.reshape(*images.shape[:-3], size, size, 3)


def strip(images: np.ndarray, scale: int = 2, gap: int = 2) -> np.ndarray:
    """Images side by side on a white background, each enlarged `scale` times (nearest neighbour)."""
    big = np.repeat(np.repeat(images, scale, axis=-3), scale, axis=-2)
    n, h, w, _ = big.shape
    canvas = np.full((h, n * w + (n - 1) * gap, 3), 255, np.uint8)
    for i, img in enumerate(big):
        canvas[:, i * (w + gap) : i * (w + gap) + w] = img
    return canvas


def display_size(images: np.ndarray, size: int = 128) -> np.ndarray:
    return resize(images, size) if images.shape[-2] < size else images


def save_video(path: Path, frames: np.ndarray, fps: int = 20) -> None:
    """An MP4 (mp4v) of uint8 RGB frames."""
    frames = display_size(frames)
    h, w = frames.shape[1:3]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), fps, (w, h))
    if not writer.isOpened():
        raise HtmError(f"could not open a video writer for {path}")
    for frame in frames:
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()


def contact_sheet(images: np.ndarray, columns: int = 20, limit: int = 100) -> np.ndarray:
    """Up to `limit` images in a grid, `columns` per row, empty cells white."""
    shown = display_size(images[:limit], 64)
    rows = -(-len(shown) // columns)
    grid = np.full((rows * columns, *shown.shape[1:]), 255, np.uint8)
    grid[: len(shown)] = shown
    return np.concatenate([strip(grid[r * columns : (r + 1) * columns], scale=1) for r in range(rows)])


def save_gif(path: Path, frames: np.ndarray, frame_ms: int = 400) -> None:
    """An animated GIF of uint8 RGB frames, shown at display size."""
    animation = cv2.Animation()
    animation.frames = [cv2.cvtColor(f, cv2.COLOR_RGB2BGR) for f in display_size(frames)]
    animation.durations = [frame_ms] * len(frames)
    if not cv2.imwriteanimation(str(path), animation):
        raise HtmError(f"could not write {path}; check that its folder is writable")


def wrapped_strip(images: np.ndarray, per_row: int = 8, scale: int = 2, gap: int = 2) -> np.ndarray:
    """A strip that wraps into rows of at most `per_row` images, so long plans stay readable."""
    shown = display_size(images, 64)
    rows = []
    for start in range(0, len(shown), per_row):
        row = strip(shown[start : start + per_row], scale, gap)
        full_width = per_row * (row.shape[0] + gap) - gap if len(shown) > per_row else row.shape[1]
        padded = np.full((row.shape[0], full_width, 3), 255, np.uint8)
        padded[:, : row.shape[1]] = row
        rows.append(padded)
    spacer = np.full((gap, rows[0].shape[1], 3), 255, np.uint8)
    parts = [part for row in rows for part in (row, spacer)][:-1]
    return np.concatenate(parts)
