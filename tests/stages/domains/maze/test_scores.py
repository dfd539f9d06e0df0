from __future__ import annotations

import cv2
import numpy as np

from stages.core.seeds import context_rng
from stages.domains.maze.domain import MazeDomain
from stages.domains.maze.layout import cell_centre, encode
from stages.domains.maze.scores import BALL_RADIUS_SHOWN, score_plan

CORRIDOR = np.array(
    [[1, 1, 1, 1, 1, 1, 1]] + [[1, 0, 0, 1, 0, 0, 1]] * 4 + [[1, 0, 0, 0, 0, 0, 1]] + [[1] * 7]
)
"""A wall across the middle column, open only at the bottom row."""


def with_ball(image: np.ndarray, pixel: np.ndarray) -> np.ndarray:
    """The image with a pure green disc of the ball's size painted at a (row, col) pixel."""
    painted = image.copy()
    radius = BALL_RADIUS_SHOWN * image.shape[0] / 7
    rows, cols = np.mgrid[: image.shape[0], : image.shape[1]]
    painted[np.hypot(rows - pixel[0], cols - pixel[1]) <= radius] = (0, 255, 0)
    return painted


def resized(images: np.ndarray, size: int) -> np.ndarray:
    return np.stack([cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA) for image in images])


def test_a_legal_trajectory_scores_full_marks_at_both_sizes(domain: MazeDomain) -> None:
    rng = context_rng(0, 5)
    context = domain.sample_context(rng)
    domain.reset(context, domain.sample_state(context, rng))
    plan = [domain.render()]
    for action in domain.sample_actions(rng, 12):
        domain.step(action)
        plan.append(domain.render())
    frames, context_image = np.stack(plan), domain.render_context()
    for size in (64, 32):
        scores = score_plan(
            resized(frames, size), resized(context_image[None], size)[0], resized(frames[-1:], size)[0]
        )
        assert (scores.fidelity, scores.feasibility, scores.completeness) == (1.0, 1.0, 1.0), size


def test_a_plan_through_a_wall_is_caught(domain: MazeDomain) -> None:
    context = encode(CORRIDOR)
    start = np.array([*cell_centre(CORRIDOR, (2, 2)), 0, 0], np.float32)
    domain.reset(context, start)
    context_image = domain.render_context()
    xs = np.linspace(cell_centre(CORRIDOR, (2, 2))[0], cell_centre(CORRIDOR, (2, 4))[0], 6)
    pixels = domain.world_to_pixel(np.stack([xs, np.full(6, start[1])], axis=1))
    through = np.stack([with_ball(context_image, pixel) for pixel in pixels])
    scores = score_plan(through, context_image, through[-1])
    assert scores.feasibility < 0.7 and scores.fidelity < 1.0
    jump = np.stack([through[0], through[-1]])
    assert score_plan(jump, context_image, jump[-1]).feasibility == 0.0
    lone = score_plan(through[:1], context_image, through[-1])
    assert lone.completeness == 0.0, "the goal lies across the wall from the plan's last image"
