"""Insertion plan scores, read off the images by colour segmentation of the blue shape and the red wall.

The context image shows the agent's own shape, so it is the reference for what a faithful image holds: one
blue piece that, turned and moved, covers the context's piece (their intersection over union at the best
turn is at least ``MIN_SHAPE_IOU``), and that stays off the wall. Two consecutive plan images are one step
apart when the piece's centre moves at most one step's travel without crossing the wall, and the first piece
turned by at most one step's turn covers the second as well as a faithful image covers the context. The
scores evaluate plans and are never used for planning; thresholds are in pixels derived from the image
size, so plans made at a lower internal resolution are scored by the same rules. Different shapes of
similar outline (common among small ones) are not told apart at 32 x 32.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from stages.domains.insertion.geometry import CELL, TABLE_HALF
from stages.domains.segmentation import dominant_channel_mask

MIN_PIECE_CELLS = 0.5
"""Blue pieces smaller than this many cells are specks and ignored."""
MIN_SHAPE_IOU = 0.6
"""Least IoU, at the best turn, between an image's piece and the context's for the shape to be kept."""
MAX_WALL_OVERLAP_CELLS = 0.5
"""A piece covering more than this many cells of the context's wall pixels is drawn inside the wall."""
MAX_STEP_M = 0.07
"""Longest move of the shape's centre in one step (0.04 per axis, plus the turn of an off-centre push)."""
MAX_TURN_RAD = 0.1
"""Largest turn in one step (0.08 from the torques, plus the moment of the push)."""
TURN_TOLERANCE_RAD = 0.2
"""Slack on the turn measured from pixels (a few pixels' worth on a small shape)."""
STEP_TOLERANCE_PX = 1.0
TURNS = np.deg2rad(np.arange(-180.0, 180.0, 5.0))
SEGMENT_SAMPLE_SPACING_PX = 0.25


@dataclass(frozen=True)
class Piece:
    """The blue shape found in one image."""

    mask: np.ndarray
    centroid: tuple[float, float]
    """(row, col) in pixels."""


def blue_mask(images: np.ndarray) -> np.ndarray:
    return dominant_channel_mask(images, 2)


def red_mask(images: np.ndarray) -> np.ndarray:
    return dominant_channel_mask(images, 0)


def cell_area_px(size_px: int) -> float:
    return (CELL * size_px / (2 * TABLE_HALF)) ** 2


def pieces(image: np.ndarray) -> list[Piece]:
    """The blue pieces (8-connected) of one image, largest first, specks dropped."""
    size = np.asarray(image).shape[-2]
    min_area = MIN_PIECE_CELLS * cell_area_px(size)
    mask = blue_mask(image).astype(np.uint8)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    kept = [label for label in range(1, count) if stats[label, cv2.CC_STAT_AREA] >= min_area]
    kept.sort(key=lambda label: -stats[label, cv2.CC_STAT_AREA])
    return [Piece(labels == i, (float(centroids[i][1]), float(centroids[i][0]))) for i in kept]


def single_piece(image: np.ndarray) -> Piece | None:
    found = pieces(image)
    return found[0] if len(found) == 1 else None


def _placed(piece: Piece, turn: float, centre: tuple[float, float]) -> np.ndarray:
    """The piece's mask turned by `turn` (radians, counter-clockwise on the table) and moved to `centre`."""
    row, col = piece.centroid
    matrix = cv2.getRotationMatrix2D((col, row), math.degrees(turn), 1.0)
    matrix[:, 2] += np.array([centre[1] - col, centre[0] - row])
    height, width = piece.mask.shape
    moved = cv2.warpAffine(piece.mask.astype(np.float32), matrix, (width, height), flags=cv2.INTER_LINEAR)
    return moved >= 0.5


def turn_ious(reference: Piece, target: Piece) -> np.ndarray:
    """IoU of `reference` turned by each of ``TURNS`` and moved onto `target`'s centre, with `target`."""
    ious = np.zeros(len(TURNS))
    for i, turn in enumerate(TURNS):
        moved = _placed(reference, float(turn), target.centroid)
        union = int(np.count_nonzero(moved | target.mask))
        ious[i] = int(np.count_nonzero(moved & target.mask)) / union if union else 0.0
    return ious


def is_faithful(image: np.ndarray, reference: Piece | None, wall: np.ndarray) -> bool:
    """One blue piece, the context's shape (turned and moved), and not drawn over the wall."""
    piece = single_piece(image)
    if piece is None or reference is None:
        return False
    if np.count_nonzero(piece.mask & wall) > MAX_WALL_OVERLAP_CELLS * cell_area_px(wall.shape[0]):
        return False
    return float(turn_ious(reference, piece).max()) >= MIN_SHAPE_IOU


def crosses_wall(start: tuple[float, float], end: tuple[float, float], wall: np.ndarray) -> bool:
    count = max(2, math.ceil(math.dist(start, end) / SEGMENT_SAMPLE_SPACING_PX) + 1)
    t = np.linspace(0.0, 1.0, count)
    rows = np.clip(np.rint(start[0] + t * (end[0] - start[0])).astype(int), 0, wall.shape[0] - 1)
    cols = np.clip(np.rint(start[1] + t * (end[1] - start[1])).astype(int), 0, wall.shape[1] - 1)
    return bool(wall[rows, cols].any())


def small_turn_iou(first: Piece, second: Piece) -> float:
    """How well `first`, turned by at most one step's turn and moved, covers `second` (best IoU)."""
    small = np.abs(TURNS) <= MAX_TURN_RAD + TURN_TOLERANCE_RAD
    return float(turn_ious(first, second)[small].max())


def is_one_step(image: np.ndarray, next_image: np.ndarray, wall: np.ndarray) -> bool:
    """Whether one action step can take the shape in `image` to the shape in `next_image`."""
    first, second = single_piece(image), single_piece(next_image)
    if first is None or second is None:
        return False
    metres_per_pixel = 2 * TABLE_HALF / wall.shape[0]
    if math.dist(first.centroid, second.centroid) > MAX_STEP_M / metres_per_pixel + STEP_TOLERANCE_PX:
        return False
    if crosses_wall(first.centroid, second.centroid, wall):
        return False
    return small_turn_iou(first, second) >= MIN_SHAPE_IOU


def fidelity(plan: np.ndarray, context_image: np.ndarray) -> float:
    if len(plan) == 0:
        return 0.0
    reference, wall = single_piece(context_image), red_mask(context_image)
    return float(np.mean([is_faithful(image, reference, wall) for image in plan]))


def feasibility(plan: np.ndarray, context_image: np.ndarray) -> float:
    """Fraction of consecutive pairs one step apart; a single image scores 1.0 when it shows one piece."""
    wall = red_mask(context_image)
    if len(plan) < 2:
        return 1.0 if len(plan) == 1 and single_piece(plan[0]) is not None else 0.0
    return float(np.mean([is_one_step(plan[i], plan[i + 1], wall) for i in range(len(plan) - 1)]))


def completeness(plan: np.ndarray, goal_image: np.ndarray, context_image: np.ndarray) -> float:
    if len(plan) == 0:
        return 0.0
    return 1.0 if is_one_step(plan[-1], goal_image, red_mask(context_image)) else 0.0


def agent_pixel(image: np.ndarray) -> np.ndarray | None:
    """(row, col) pixel centre of the largest blue piece (the shape) of a uint8 (h, w, 3) image; None where
    the image shows none."""
    found = pieces(image)
    return np.asarray(found[0].centroid, np.float64) if found else None
