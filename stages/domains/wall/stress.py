"""The block-wall stress split: held-out tasks where the way is tight, in labelled strata.

Every stratum draws its wall inside the training context range, and all but `in_gap` put start and goal on
opposite sides of the wall with the straight line between them blocked:

- `narrow_gap`: the wall pushed towards the table's top or bottom edge (|y| >= 0.20), so one way round is
  between 0.24 (exactly the block's side) and 0.30 wide; start and goal lie on that side of the wall's
  centre, where the narrow way is the shorter one.
- `edge_corridor`: the wall near the table's left or right edge (|x| >= 0.38), and start or goal in the
  corridor between the wall and that edge (0.24 to 0.36 wide).
- `wall_face`: start or goal pressed against one of the wall's long faces.
- `table_corner`: start or goal in a corner of the table.
- `in_gap`: the wall pushed towards an edge as in `narrow_gap`, and start or goal inside the narrow gap,
  between the wall's end and the table's edge.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from stages.domains.base import Domain
from stages.domains.wall.geometry import (
    CONTEXT_HIGH,
    CONTEXT_LOW,
    FACE_GAP,
    INFLATED_HALF,
    MAX_TRIES,
    STATE_LIMIT,
)
from stages.domains.wall.tasks import is_blocked

STRATA = ("narrow_gap", "edge_corridor", "wall_face", "table_corner", "in_gap")
TASKS = 50
"""Size of the split: ten tasks per stratum, the strata taking turns by index."""
NARROW_Y = 0.20
"""Smallest |y| of a `narrow_gap` or `in_gap` wall: its narrow way is at most 0.30 wide."""
CORRIDOR_X = 0.38
"""Smallest |x| of an `edge_corridor` wall: its corridor is at most 0.36 wide."""
CORNER = 0.06
"""A state within this distance of two table edges is in a corner."""
MIN_DISTANCE = 0.5
"""Start and goal of an `in_gap` task are at least this far apart."""

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]
LIMIT = STATE_LIMIT - 1e-5
"""Largest |coordinate| drawn, so that float32 rounding stays on the table."""


def stratum_of(index: int) -> str:
    return STRATA[index % len(STRATA)]


def stress_task(domain: Domain, rng: np.random.Generator, stratum: str) -> Triple:
    """Context, start and goal of one task of `stratum`; the constrained state is the start or the goal at
    random."""
    if stratum not in STRATA:
        raise ValueError(f"unknown stratum {stratum!r}; choose one of {', '.join(STRATA)}")
    for _ in range(MAX_TRIES):
        context, special, other = _DRAWS[stratum](domain, rng)
        if _acceptable(domain, stratum, context, special, other):
            start, goal = (special, other) if rng.random() < 0.5 else (other, special)
            return context, start, goal
    raise RuntimeError(f"no {stratum} task found in {MAX_TRIES} tries")


def _acceptable(
    domain: Domain, stratum: str, context: np.ndarray, special: np.ndarray, other: np.ndarray
) -> bool:
    if domain.validate_state(context, special) or domain.validate_state(context, other):
        return False
    if stratum == "in_gap":
        return domain.distance(special, other) >= MIN_DISTANCE
    return is_blocked(context, special, other)


def _f32(*values: float) -> np.ndarray:
    return np.array(values, np.float32)


def _sign(rng: np.random.Generator) -> float:
    return 1.0 if rng.random() < 0.5 else -1.0


def _uniform_state(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-LIMIT, LIMIT, size=2).astype(np.float32)


def _edge_wall(rng: np.random.Generator, axis: int, least: float) -> np.ndarray:
    """A wall in the context range whose |coordinate| along `axis` is at least `least`."""
    context = rng.uniform(CONTEXT_LOW, CONTEXT_HIGH)
    context[axis] = _sign(rng) * rng.uniform(least, CONTEXT_HIGH[axis])
    return context.astype(np.float32)


def _beyond(rng: np.random.Generator, centre: float, half: float, side: float) -> float:
    """A coordinate between the wall's inflated face on `side` and the table's edge there."""
    return side * rng.uniform(side * centre + half + FACE_GAP, LIMIT)


def _along_wall(rng: np.random.Generator, centre: float) -> float:
    """A y within the wall's inflated extent, on the table."""
    low = max(-LIMIT, centre - INFLATED_HALF[1] + FACE_GAP)
    high = min(LIMIT, centre + INFLATED_HALF[1] - FACE_GAP)
    return float(rng.uniform(low, high))


def _narrow_gap(domain: Domain, rng: np.random.Generator) -> Triple:
    context = _edge_wall(rng, 1, NARROW_Y)
    side = float(np.sign(context[1]))
    states = [_uniform_state(rng) for _ in range(2)]
    for state in states:
        state[1] = side * rng.uniform(side * float(context[1]), LIMIT)
    return context, states[0], states[1]


def _edge_corridor(domain: Domain, rng: np.random.Generator) -> Triple:
    context = _edge_wall(rng, 0, CORRIDOR_X)
    side = float(np.sign(context[0]))
    x = _beyond(rng, float(context[0]), INFLATED_HALF[0], side)
    return context, _f32(x, _along_wall(rng, float(context[1]))), _uniform_state(rng)


def _wall_face(domain: Domain, rng: np.random.Generator) -> Triple:
    context = domain.sample_context(rng)
    x = float(context[0]) + _sign(rng) * (INFLATED_HALF[0] + FACE_GAP)
    return context, _f32(x, _along_wall(rng, float(context[1]))), _uniform_state(rng)


def _table_corner(domain: Domain, rng: np.random.Generator) -> Triple:
    context = domain.sample_context(rng)
    corner = _f32(*(_sign(rng) * rng.uniform(LIMIT - CORNER, LIMIT) for _ in range(2)))
    return context, corner, _uniform_state(rng)


def _in_gap(domain: Domain, rng: np.random.Generator) -> Triple:
    context = _edge_wall(rng, 1, NARROW_Y)
    side = float(np.sign(context[1]))
    x = rng.uniform(context[0] - INFLATED_HALF[0], context[0] + INFLATED_HALF[0])
    y = _beyond(rng, float(context[1]), INFLATED_HALF[1], side)
    return context, _f32(x, y), _uniform_state(rng)


_DRAWS: dict[str, Callable[[Domain, np.random.Generator], Triple]] = {
    "narrow_gap": _narrow_gap,
    "edge_corridor": _edge_corridor,
    "wall_face": _wall_face,
    "table_corner": _table_corner,
    "in_gap": _in_gap,
}
