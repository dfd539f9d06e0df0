"""Plan-quality scores read off the images of a visual plan by colour segmentation.

For domains that show a green block moved around red obstacles on a light grey table, seen from above;
each such domain supplies its :class:`SceneGeometry` (block size, step length, image scale). The scores
evaluate plans and are never used for planning. Every threshold is expressed in pixels derived from the
image size through the geometry, so plans made at a lower internal resolution are scored with the same rules.

Images are RGB arrays of shape (H, W, 3), a plan is an array (T, H, W, 3); uint8 in [0, 255] is expected,
and floating-point images in [0, 1] are rescaled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from stages.domains.base import PlanScores

COLOUR_MARGIN = 60
"""A pixel is green (red) when its G (R) channel exceeds both other channels by at least this much."""

MIN_COMPONENT_FRACTION = 0.15
"""Green components smaller than this fraction of the expected block area are ignored as specks."""

BLOCK_AREA_RANGE = (0.5, 1.6)
"""A faithful block's area lies within these multiples of the expected block area."""

OBSTACLE_MIN_IOU = 0.6
"""Least IoU between an image's red mask and the context's for the obstacle to count as unchanged."""

SEGMENT_SAMPLE_SPACING_PX = 0.25


@dataclass(frozen=True)
class SceneGeometry:
    """Scale of the images being scored and the motion limits of one action step."""

    metres_per_pixel: float
    block_side_m: float
    max_step_m: float
    """Longest displacement of the block in one action step."""
    step_tolerance_px: float = 1.0

    @classmethod
    def for_image_size(
        cls, size_px: int, field_of_view_m: float, block_side_m: float, max_step_m: float
    ) -> SceneGeometry:
        """The geometry of square images of `size_px` showing `field_of_view_m` of the table."""
        return cls(field_of_view_m / size_px, block_side_m, max_step_m)

    @property
    def expected_block_area_px(self) -> float:
        return (self.block_side_m / self.metres_per_pixel) ** 2

    @property
    def max_step_px(self) -> float:
        return self.max_step_m / self.metres_per_pixel + self.step_tolerance_px


@dataclass(frozen=True)
class Component:
    """One connected region of the green mask."""

    area_px: int
    centroid: tuple[float, float]
    """(row, col) in pixels."""


def _as_int_rgb(images: np.ndarray) -> np.ndarray:
    array = np.asarray(images)
    if array.shape[-1] != 3:
        raise ValueError(f"expected RGB images with a trailing axis of 3, got shape {array.shape}")
    if np.issubdtype(array.dtype, np.floating) and array.size and float(array.max()) <= 1.0:
        array = array * 255.0
    return array.astype(np.int32)


def dominant_channel_mask(images: np.ndarray, channel: int) -> np.ndarray:
    """Boolean mask (..., H, W) of pixels whose `channel` exceeds both others by COLOUR_MARGIN."""
    rgb = _as_int_rgb(images)
    others = [c for c in range(3) if c != channel]
    rivals = np.maximum(rgb[..., others[0]], rgb[..., others[1]])
    return rgb[..., channel] - rivals >= COLOUR_MARGIN


def green_mask(images: np.ndarray) -> np.ndarray:
    """Boolean mask (..., H, W) of pixels whose green channel clearly dominates red and blue."""
    return dominant_channel_mask(images, 1)


def red_mask(images: np.ndarray) -> np.ndarray:
    """Boolean mask (..., H, W) of pixels whose red channel clearly dominates green and blue."""
    return dominant_channel_mask(images, 0)


def block_components(image: np.ndarray, geometry: SceneGeometry) -> list[Component]:
    """Connected components (8-connected) of one image's green mask, largest first, specks dropped."""
    min_area = MIN_COMPONENT_FRACTION * geometry.expected_block_area_px
    mask = green_mask(image).astype(np.uint8)
    count, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    components = [
        Component(area_px=int(stats[label, cv2.CC_STAT_AREA]), centroid=_row_col(centroids[label]))
        for label in range(1, count)
        if stats[label, cv2.CC_STAT_AREA] >= min_area
    ]
    return sorted(components, key=lambda component: -component.area_px)


def _row_col(xy: np.ndarray) -> tuple[float, float]:
    return float(xy[1]), float(xy[0])


def _single_block(image: np.ndarray, geometry: SceneGeometry) -> Component | None:
    components = block_components(image, geometry)
    return components[0] if len(components) == 1 else None


def _block_has_expected_size(block: Component, geometry: SceneGeometry) -> bool:
    low, high = BLOCK_AREA_RANGE
    expected = geometry.expected_block_area_px
    return low * expected <= block.area_px <= high * expected


def _dilated(mask: np.ndarray) -> np.ndarray:
    kernel = np.ones((3, 3), np.uint8)
    return cv2.dilate(mask.astype(np.uint8), kernel).astype(bool)


def obstacle_iou(image: np.ndarray, context_image: np.ndarray) -> float:
    """IoU of the red masks of an image and the context, outside the (slightly dilated) block pixels.

    Two images without any red pixel agree perfectly (IoU 1).
    """
    visible = ~(_dilated(green_mask(image)) | _dilated(green_mask(context_image)))
    image_red = red_mask(image) & visible
    context_red = red_mask(context_image) & visible
    union = int(np.count_nonzero(image_red | context_red))
    if union == 0:
        return 1.0
    return int(np.count_nonzero(image_red & context_red)) / union


def is_faithful(image: np.ndarray, context_image: np.ndarray, geometry: SceneGeometry) -> bool:
    """Exactly one block of plausible size, and the obstacle where the context has it."""
    block = _single_block(image, geometry)
    if block is None or not _block_has_expected_size(block, geometry):
        return False
    return obstacle_iou(image, context_image) >= OBSTACLE_MIN_IOU


def fidelity(plan: np.ndarray, context_image: np.ndarray, geometry: SceneGeometry) -> float:
    """Fraction of plan images that are faithful (see :func:`is_faithful`); 0.0 for an empty plan."""
    if len(plan) == 0:
        return 0.0
    return float(np.mean([is_faithful(image, context_image, geometry) for image in plan]))


def segment_crosses(start: tuple[float, float], end: tuple[float, float], obstacle_mask: np.ndarray) -> bool:
    """Whether any point sampled densely along the straight segment from start to end lies in the mask.

    Points are (row, col) in pixels; the endpoints are included.
    """
    length = math.dist(start, end)
    count = max(2, math.ceil(length / SEGMENT_SAMPLE_SPACING_PX) + 1)
    t = np.linspace(0.0, 1.0, count)
    rows = np.rint(start[0] + t * (end[0] - start[0])).astype(int)
    cols = np.rint(start[1] + t * (end[1] - start[1])).astype(int)
    height, width = obstacle_mask.shape
    rows = np.clip(rows, 0, height - 1)
    cols = np.clip(cols, 0, width - 1)
    return bool(obstacle_mask[rows, cols].any())


def _one_step_between(
    start: Component, end: Component, obstacle_mask: np.ndarray, geometry: SceneGeometry
) -> bool:
    if math.dist(start.centroid, end.centroid) > geometry.max_step_px:
        return False
    return not segment_crosses(start.centroid, end.centroid, obstacle_mask)


def is_one_step_feasible(
    image: np.ndarray, next_image: np.ndarray, context_image: np.ndarray, geometry: SceneGeometry
) -> bool:
    """Whether the block moves from image to next_image in one action step.

    Both images must show exactly one block, and its centroid may move at most ``max_step_px`` without
    the straight path crossing the context's obstacle.
    """
    start = _single_block(image, geometry)
    end = _single_block(next_image, geometry)
    if start is None or end is None:
        return False
    return _one_step_between(start, end, red_mask(context_image), geometry)


def feasibility(plan: np.ndarray, context_image: np.ndarray, geometry: SceneGeometry) -> float:
    """Fraction of consecutive image pairs that are one-step feasible (see :func:`is_one_step_feasible`).

    A plan with fewer than two images has no pairs: it scores 1.0 if it is a single image showing
    exactly one block, and 0.0 otherwise (an empty plan included).
    """
    if len(plan) < 2:
        single = len(plan) == 1 and _single_block(plan[0], geometry) is not None
        return 1.0 if single else 0.0
    pairs = [
        is_one_step_feasible(plan[i], plan[i + 1], context_image, geometry) for i in range(len(plan) - 1)
    ]
    return float(np.mean(pairs))


def completeness(
    plan: np.ndarray, goal_image: np.ndarray, context_image: np.ndarray, geometry: SceneGeometry
) -> float:
    """1.0 if the goal's block is one feasible step from the block in the plan's last image, else 0.0.

    An empty plan scores 0.0.
    """
    if len(plan) == 0:
        return 0.0
    return 1.0 if is_one_step_feasible(plan[-1], goal_image, context_image, geometry) else 0.0


def score_plan(
    plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray, geometry: SceneGeometry
) -> PlanScores:
    return PlanScores(
        fidelity=fidelity(plan, context_image, geometry),
        feasibility=feasibility(plan, context_image, geometry),
        completeness=completeness(plan, goal_image, context_image, geometry),
    )
