"""Arm plan scores: whether a visual plan is physically possible, judged from its images alone.

Each image is located by colour: the green block and the blue gripper are found as pixel centroids and
mapped back to the table through the camera (which is orthographic, so the map is affine at a given height).
A plan is feasible when, between every pair of consecutive images, neither the hand nor the block goes
through the wall, the block moves only while held, and a held block is never let go. The block counts as
held from the first image that shows it at the hand until one shows the two clearly apart, so that the
few centimetres of error in locating them cannot make a held block look let go.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from stages.domains.arm import geometry
from stages.domains.arm.scene import BLOCK_HALF, CAMERA_VIEW_HEIGHT, camera_axes
from stages.domains.base import PlanScores

HAND_MARK_Z = 0.095
"""Height that the centroid of the gripper's blue pixels (pads, claws and hand) is mapped back to."""
HELD_TOLERANCE = (0.045, 0.75)
"""Block and hand seen within 4.5 cm plus 0.75 pixel of each other count as the block held."""
APART = (0.07, 1.5)
"""Block and hand seen more than 7 cm plus 1.5 pixels from each other are clearly apart."""
MOVE_TOLERANCE = (0.035, 0.75)
"""A block seen to shift by more than 3.5 cm plus 0.75 pixel has moved."""


def tolerance(rule: tuple[float, float], size: int) -> float:
    """Metres of a (metres, pixels) tolerance in a ``size`` x ``size`` image (coarser images locate worse)."""
    metres, pixels = rule
    return metres + pixels * CAMERA_VIEW_HEIGHT / size


@dataclass(frozen=True)
class Sighting:
    """Where one image (``size`` pixels wide) shows the block and the hand on the table plane (None when
    not seen)."""

    block: np.ndarray | None
    hand: np.ndarray | None
    size: int = 64

    @property
    def gap(self) -> float:
        """Seen distance between block and hand (inf when either is not seen)."""
        if self.block is None or self.hand is None:
            return float("inf")
        return float(np.hypot(*(self.block - self.hand)))

    @property
    def held(self) -> bool:
        return self.gap < tolerance(HELD_TOLERANCE, self.size)

    @property
    def apart(self) -> bool:
        """Block and hand clearly apart: a held block seen like this has been let go."""
        return self.gap > tolerance(APART, self.size)


@dataclass
class PlanCheck:
    feasible: bool
    around: bool
    """The block ends on the other side of the wall from where it started without passing through it."""
    problems: list[str] = field(default_factory=list)
    sightings: list[Sighting] = field(default_factory=list)


def _channels(image: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return tuple(image[..., channel].astype(np.int32) for channel in range(3))  # type: ignore[return-value]


def green_mask(image: np.ndarray) -> np.ndarray:
    red, green, blue = _channels(image)
    return (green > 110) & (red < 90) & (blue < 90)


def blue_mask(image: np.ndarray) -> np.ndarray:
    red, green, blue = _channels(image)
    return (blue > 140) & (red < 90) & (green < 140) & (blue > green + 60)


def pixel_to_table(pixel: np.ndarray, size: int, height: float) -> np.ndarray:
    """World (x, y) at ``height`` seen at float (row, col) ``pixel`` of a ``size`` x ``size`` image."""
    position, right, up, _ = camera_axes()
    scale = CAMERA_VIEW_HEIGHT / size
    u = (float(pixel[1]) + 0.5 - size / 2) * scale
    v = (size / 2 - float(pixel[0]) - 0.5) * scale
    dz = height - position[2]
    lhs = np.array([right[:2], up[:2]])
    rhs = np.array([u - right[2] * dz, v - up[2] * dz])
    return np.linalg.solve(lhs, rhs) + position[:2]


def table_to_pixel(xy: np.ndarray, size: int, height: float) -> np.ndarray:
    """Float (row, col) of the world point (x, y, height) in a ``size`` x ``size`` image."""
    position, right, up, _ = camera_axes()
    offset = np.array([xy[0], xy[1], height]) - position
    scale = CAMERA_VIEW_HEIGHT / size
    col = float(offset @ right) / scale + size / 2 - 0.5
    row = size / 2 - 0.5 - float(offset @ up) / scale
    return np.array([row, col])


def _centroid(mask: np.ndarray) -> np.ndarray | None:
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        return None
    return np.array([rows.mean(), cols.mean()])


def locate(image: np.ndarray) -> Sighting:
    return sighting(green_mask(image), blue_mask(image))


def sighting(block_mask: np.ndarray, hand_mask: np.ndarray) -> Sighting:
    """Where (size, size) masks of the block's green and the gripper's blue pixels put them on the table."""
    size = block_mask.shape[0]
    block_px, hand_px = _centroid(block_mask), _centroid(hand_mask)
    block = None if block_px is None else pixel_to_table(block_px, size, BLOCK_HALF)
    hand = None if hand_px is None else pixel_to_table(hand_px, size, HAND_MARK_Z)
    return Sighting(block, hand, size)


def check_plan(images: np.ndarray) -> PlanCheck:
    """Feasibility of a plan (images start to goal) and whether it takes the block around the wall.

    An intermediate image where the arm hides the block or the gripper is skipped: the images on either
    side of it are compared instead. The start and the goal must show both.
    """
    problems, sightings = _walk(images, _transition_problems)
    feasible = not problems
    first, last = sightings[0].block, sightings[-1].block
    around = (
        feasible
        and first is not None
        and last is not None
        and geometry.wall_side(first) != geometry.wall_side(last)
    )
    return PlanCheck(feasible, around, problems, sightings)


Transition = Callable[[str, Sighting, Sighting, bool], list[str]]
"""What is impossible between two seen images (where, before, after, whether the block is held before)."""


def _walk(images: np.ndarray, transition: Transition) -> tuple[list[str], list[Sighting]]:
    """Each image located, and the problems of a plan: start or goal not showing block and gripper, else
    those ``transition`` finds between consecutive seen images, the block counted as held from the first
    image that shows it at the hand until one shows the two clearly apart."""
    sightings = [locate(image) for image in images]
    problems = [
        f"image {index}: the {'block' if sightings[index].block is None else 'gripper'} is not visible"
        for index in (0, len(sightings) - 1)
        if not _complete(sightings[index])
    ]
    if not problems:
        seen = [index for index, sighting in enumerate(sightings) if _complete(sighting)]
        held = sightings[0].held
        for a, b in zip(seen, seen[1:], strict=False):
            problems += transition(f"images {a}-{b}", sightings[a], sightings[b], held)
            held = (held and not sightings[b].apart) or sightings[b].held
    return problems, sightings


def _complete(sighting: Sighting) -> bool:
    return sighting.block is not None and sighting.hand is not None


def _transition_problems(where: str, before: Sighting, after: Sighting, held: bool) -> list[str]:
    """What is impossible between two seen images; ``held``: whether the block is in the hand at ``before``
    (grasped when seen held, and in the hand until seen clearly apart from it)."""
    assert before.block is not None and before.hand is not None
    assert after.block is not None and after.hand is not None
    problems = []
    if geometry.through_wall(before.hand, after.hand):
        problems.append(f"{where}: the hand passes through the wall")
    if geometry.through_wall(before.block, after.block):
        problems.append(f"{where}: the block passes through the wall")
    moved = float(np.hypot(*(after.block - before.block))) > tolerance(MOVE_TOLERANCE, before.size)
    if moved and not held:
        problems.append(f"{where}: the block moves without being held")
    if held and after.apart:
        problems.append(f"{where}: the block is let go")
    return problems


def score_plan(plan: np.ndarray, goal_image: np.ndarray) -> PlanScores:
    """Fidelity: share of images showing both block and gripper. Feasibility: share of the transitions
    between seen images without a violation (1.0 exactly when the plan is feasible). Completeness: 1.0 when
    the plan is feasible and its last image shows the block where the goal image does."""
    check = check_plan(plan)
    sightings = check.sightings
    seen = sum(_complete(s) for s in sightings)
    violating = {problem.split(":")[0] for problem in check.problems if problem.startswith("images")}
    feasibility = 1.0 if check.feasible else max(0.0, 1.0 - max(len(violating), 1) / max(seen - 1, 1))
    goal, last = locate(goal_image).block, sightings[-1].block
    close = tolerance(MOVE_TOLERANCE, len(goal_image))
    reaches = goal is not None and last is not None and float(np.hypot(*(goal - last))) < close
    return PlanScores(seen / len(sightings), feasibility, float(check.feasible and reaches))


def agent_pixel(image: np.ndarray) -> np.ndarray | None:
    """(row, col) pixel centre of the block's green pixels in a uint8 (h, w, 3) image; None where
    none show."""
    return _centroid(green_mask(image))


EDGE_STEPS = 10
"""Data steps an edge of the graph may stand for: the energy model's positives lie 1 to 10 steps ahead."""


def check_plan_within(images: np.ndarray, steps: int = EDGE_STEPS, step: float = 0.03) -> PlanCheck:
    """Feasibility of a plan whose every edge may stand for up to ``steps`` actions of ``step`` metres:
    between consecutive images the hand may reach a free block, grasp it and carry it, if the straight
    way there and on fits within the edge's travel and misses the wall; a block still may not move with no
    hand near it at the end, nor a held block be let go (the arm has no release)."""
    problems, sightings = _walk(images, partial(_edge_problems, travel=steps * step))
    return PlanCheck(not problems, False, problems, sightings)


def _edge_problems(where: str, before: Sighting, after: Sighting, held: bool, travel: float) -> list[str]:
    """What no ``travel`` metres of hand movement can do between two seen images."""
    assert before.block is not None and before.hand is not None
    assert after.block is not None and after.hand is not None
    slack = tolerance(MOVE_TOLERANCE, before.size)
    moved = float(np.hypot(*(after.block - before.block))) > slack
    way = [before.hand, after.hand] if held or not moved else [before.hand, before.block, after.block]
    legs = list(zip(way, way[1:], strict=False))
    problems = []
    if any(geometry.through_wall(a, b) for a, b in legs):
        problems.append(f"{where}: the way passes through the wall")
    if sum(float(np.hypot(*(b - a))) for a, b in legs) > travel + 2 * slack:
        problems.append(f"{where}: longer than the edge's {travel:.2f} m of hand travel")
    if held and after.apart:
        problems.append(f"{where}: the block is let go")
    if moved and not held and not after.held:
        problems.append(f"{where}: the block moves with no hand at it")
    return problems
