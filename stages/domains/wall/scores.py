"""Block-wall plan scores: colour segmentation of the green cube and the red wall."""

from __future__ import annotations

import numpy as np

from stages.domains.base import PlanScores
from stages.domains.segmentation import SceneGeometry, block_components
from stages.domains.segmentation import score_plan as score_segmented_plan
from stages.domains.wall.geometry import BLOCK_HALF, TABLE_HALF
from stages.domains.wall.spec import SPEC


def geometry(size_px: int) -> SceneGeometry:
    """The block-wall scene at `size_px` x `size_px` pixels."""
    return SceneGeometry.for_image_size(size_px, 2 * TABLE_HALF, 2 * BLOCK_HALF, SPEC.action_bound * 2**0.5)


def score_plan(plan: np.ndarray, context_image: np.ndarray, goal_image: np.ndarray) -> PlanScores:
    return score_segmented_plan(
        plan, context_image, goal_image, geometry(np.asarray(context_image).shape[-2])
    )


def agent_pixel(image: np.ndarray) -> np.ndarray | None:
    """(row, col) pixel centre of the largest block-coloured region of a uint8 (h, w, 3) image; None where
    the image shows none."""
    components = block_components(image, geometry(np.asarray(image).shape[0]))
    return np.asarray(components[0].centroid, np.float64) if components else None
