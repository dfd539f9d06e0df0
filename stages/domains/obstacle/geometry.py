"""Obstacle-domain geometry: a square block among three capsule links joined end to end.

A context is the chain's four joints, flattened to 8 floats (x0, y0, ..., x3, y3); link i joins joint i
to joint i + 1. Every test here is exact 2-D geometry on the block's square and the links' capsules, so
it needs no simulator; the MuJoCo scene only mirrors it for rendering (and for the contact tests).
"""

from __future__ import annotations

import numpy as np

TABLE_HALF = 1.4
BLOCK_HALF = 0.16
LINK_RADIUS = 0.1
STATE_LIMIT = TABLE_HALF - BLOCK_HALF
"""Block centres lie in [-STATE_LIMIT, STATE_LIMIT]^2: the block stays on the table."""

LINK_LENGTH_RANGE = (0.55, 0.95)
"""Training range of each link's length."""
TURN_RANGE_DEG = (60.0, 120.0)
"""Training range of the magnitude of each joint's turn (0 would continue straight on); signs are random."""
JOINT_LIMIT = 0.92
"""Training joints lie in [-JOINT_LIMIT, JOINT_LIMIT]^2, so the block always fits between chain and edge."""
END_CLEARANCE = 0.7
"""Least distance between the first and the last link's centre lines in training contexts: more than
2 * LINK_RADIUS + 2 * sqrt(2) * BLOCK_HALF, so the block passes between them and the chain never closes a
loop (with JOINT_LIMIT, this is what keeps the free space connected)."""

MIN_LINK_LENGTH = 2 * LINK_RADIUS
"""A link shorter than the capsule's diameter is rejected in task files."""
MAX_TRIES = 10_000


def joints_of(context: np.ndarray) -> np.ndarray:
    """(4, 2) float64 joints of a flat context."""
    return np.asarray(context, np.float64).reshape(4, 2)


def links_of(context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(3, 2) start points and (3, 2) end points of the links."""
    joints = joints_of(context)
    return joints[:-1], joints[1:]


def point_segment_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(..., S) distance of each point (..., 2) to each segment (S, 2) -> (S, 2)."""
    points = np.asarray(points, np.float64)[..., None, :]
    delta = ends - starts
    length2 = np.maximum(np.sum(delta * delta, axis=-1), 1e-12)
    t = np.clip(np.sum((points - starts) * delta, axis=-1) / length2, 0.0, 1.0)
    closest = starts + t[..., None] * delta
    return np.linalg.norm(points - closest, axis=-1)


def _point_square_distances(points: np.ndarray, centres: np.ndarray, half: float) -> np.ndarray:
    """(N, S) distance of points (S, 2) to squares centred at (N, 2)."""
    gap = np.abs(points[None, :, :] - centres[:, None, :]) - half
    return np.linalg.norm(np.maximum(gap, 0.0), axis=-1)


def _segments_cross_squares(
    centres: np.ndarray, half: float, starts: np.ndarray, ends: np.ndarray
) -> np.ndarray:
    """(N, S) whether each segment passes through each square (slab test, closed boxes)."""
    delta = (ends - starts)[None]
    low = np.zeros((len(centres), len(starts)))
    high = np.ones_like(low)
    for axis in range(2):
        d = delta[..., axis]
        lo_face = centres[:, None, axis] - half - starts[None, :, axis]
        hi_face = centres[:, None, axis] + half - starts[None, :, axis]
        flat = np.abs(d) < 1e-12
        safe = np.where(flat, 1.0, d)
        t0, t1 = lo_face / safe, hi_face / safe
        near, far = np.minimum(t0, t1), np.maximum(t0, t1)
        inside = (lo_face <= 0.0) & (hi_face >= 0.0)
        low = np.where(flat, np.where(inside, low, 2.0), np.maximum(low, near))
        high = np.where(flat, np.where(inside, high, -1.0), np.minimum(high, far))
    return low <= high


def block_link_distances(centres: np.ndarray, context: np.ndarray) -> np.ndarray:
    """(N, 3) distance from the block's square at each centre (N, 2) to each link's centre line."""
    centres = np.atleast_2d(np.asarray(centres, np.float64))
    starts, ends = links_of(context)
    offsets = np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]], np.float64) * BLOCK_HALF
    corners = centres[:, None, :] + offsets[None]
    to_corners = point_segment_distances(corners, starts, ends).min(axis=1)
    to_starts = _point_square_distances(starts, centres, BLOCK_HALF)
    to_ends = np.minimum(to_starts, _point_square_distances(ends, centres, BLOCK_HALF))
    distances = np.minimum(to_corners, to_ends)
    return np.where(_segments_cross_squares(centres, BLOCK_HALF, starts, ends), 0.0, distances)


def overlaps_many(centres: np.ndarray, context: np.ndarray) -> np.ndarray:
    """(N,) whether the block at each centre overlaps any link (open capsules)."""
    return np.any(block_link_distances(centres, context) < LINK_RADIUS, axis=-1)


def overlaps(context: np.ndarray, state: np.ndarray) -> bool:
    """Whether the block at ``state`` overlaps the obstacle of ``context``."""
    return bool(overlaps_many(np.asarray(state, np.float64)[None], context)[0])


def segment_distance(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> float:
    """Euclidean distance between segments a0-a1 and b0-b1."""
    if _segments_intersect(a0, a1, b0, b1):
        return 0.0
    ends = np.stack([a0, a1])
    others = np.stack([b0, b1])
    return float(
        min(
            point_segment_distances(ends, b0[None], b1[None]).min(),
            point_segment_distances(others, a0[None], a1[None]).min(),
        )
    )


def _segments_intersect(a0: np.ndarray, a1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> bool:
    def side(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> float:
        return float((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    return side(a0, a1, b0) * side(a0, a1, b1) < 0 and side(b0, b1, a0) * side(b0, b1, a1) < 0


def end_clearance(context: np.ndarray) -> float:
    """Distance between the centre lines of the first and the last link."""
    joints = joints_of(context)
    return segment_distance(joints[0], joints[1], joints[2], joints[3])


def link_lengths(context: np.ndarray) -> np.ndarray:
    starts, ends = links_of(context)
    return np.linalg.norm(ends - starts, axis=-1)


def turn_angles_deg(context: np.ndarray) -> np.ndarray:
    """Signed turn at the two inner joints, in degrees (0 continues straight on)."""
    starts, ends = links_of(context)
    headings = np.arctan2(*(ends - starts).T[::-1])
    turns = np.diff(headings)
    return np.degrees((turns + np.pi) % (2 * np.pi) - np.pi)


def chain_from_shape(
    origin: np.ndarray, heading: float, lengths: np.ndarray, turns_deg: np.ndarray
) -> np.ndarray:
    """The flat context of a chain starting at ``origin`` along ``heading`` (radians)."""
    headings = heading + np.concatenate([[0.0], np.cumsum(np.radians(turns_deg))])
    steps = lengths[:, None] * np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    joints = np.concatenate([np.asarray(origin, np.float64)[None], origin + np.cumsum(steps, axis=0)])
    return joints.reshape(-1).astype(np.float32)


def sample_context(rng: np.random.Generator) -> np.ndarray:
    """A chain from the training ranges, placed at random wholly inside the joint limits."""
    for _ in range(MAX_TRIES):
        lengths = rng.uniform(*LINK_LENGTH_RANGE, size=3)
        turns = rng.uniform(*TURN_RANGE_DEG, size=2) * rng.choice([-1.0, 1.0], size=2)
        shape = joints_of(chain_from_shape(np.zeros(2), rng.uniform(0, 2 * np.pi), lengths, turns))
        low, high = shape.min(axis=0), shape.max(axis=0)
        slack = 2 * JOINT_LIMIT - (high - low)
        if np.any(slack < 0.0):
            continue
        offset = -JOINT_LIMIT - low + rng.uniform(0.0, 1.0, size=2) * slack
        context = (shape + offset).reshape(-1).astype(np.float32)
        if end_clearance(context) >= END_CLEARANCE and in_training_range(context):
            return context
    raise RuntimeError(f"no obstacle chain fitted the table in {MAX_TRIES} tries")


def training_range_problems(context: np.ndarray) -> list[str]:
    """How a chain departs from the training distribution (empty when it is inside it)."""
    problems = []
    lengths, turns = link_lengths(context), np.abs(turn_angles_deg(context))
    if not _within(lengths, LINK_LENGTH_RANGE):
        problems.append(f"link lengths {np.round(lengths, 3).tolist()} outside {list(LINK_LENGTH_RANGE)}")
    if not _within(turns, TURN_RANGE_DEG):
        problems.append(f"joint turns {np.round(turns, 1).tolist()} degrees outside {list(TURN_RANGE_DEG)}")
    if not _within(joints_of(context), (-JOINT_LIMIT, JOINT_LIMIT)):
        problems.append(f"joints outside [-{JOINT_LIMIT}, {JOINT_LIMIT}]^2")
    clearance = end_clearance(context)
    if clearance < END_CLEARANCE - RANGE_TOLERANCE:
        problems.append(f"first and last link {clearance:.3f} apart (trained: at least {END_CLEARANCE})")
    return problems


RANGE_TOLERANCE = 1e-4
"""Slack for float32 rounding of contexts drawn from the training ranges."""


def _within(values: np.ndarray, bounds: tuple[float, float]) -> bool:
    low, high = bounds
    return bool(np.all(values >= low - RANGE_TOLERANCE) and np.all(values <= high + RANGE_TOLERANCE))


def in_training_range(context: np.ndarray) -> bool:
    return not training_range_problems(context)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise hull vertices of 2-D points (monotone chain); fewer than 3 when degenerate."""
    pts = sorted(map(tuple, np.asarray(points, np.float64)))

    def half(sequence: list[tuple[float, float]]) -> list[tuple[float, float]]:
        chain: list[tuple[float, float]] = []
        for p in sequence:
            while len(chain) >= 2:
                (ax, ay), (bx, by) = chain[-2], chain[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 1e-12:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1], np.float64)


def hull_depths(points: np.ndarray, context: np.ndarray) -> np.ndarray:
    """(N,) signed distance of each point inside the hull of the joints (negative outside; -inf if flat)."""
    points = np.atleast_2d(np.asarray(points, np.float64))
    hull = convex_hull(joints_of(context))
    if len(hull) < 3:
        return np.full(len(points), -np.inf)
    edges = np.roll(hull, -1, axis=0) - hull
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=-1) / np.linalg.norm(edges, axis=-1, keepdims=True)
    depths = np.einsum("nkd,kd->nk", points[:, None, :] - hull[None], normals)
    return depths.min(axis=-1)


def in_pocket_many(centres: np.ndarray, context: np.ndarray) -> np.ndarray:
    """(N,) whether the block at each centre is free and lies wholly inside the hull of the chain: a pocket
    of the obstacle, which the block fits into but cannot pass through."""
    centres = np.atleast_2d(np.asarray(centres, np.float64))
    return (hull_depths(centres, context) >= BLOCK_HALF) & ~overlaps_many(centres, context)


def free_grid(context: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Block centres on a square grid over the table and whether each is free: (n, n, 2) and (n, n)."""
    axis = np.arange(-STATE_LIMIT, STATE_LIMIT + 1e-9, spacing)
    centres = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1)
    free = ~overlaps_many(centres.reshape(-1, 2), context).reshape(centres.shape[:2])
    return centres, free


def has_pocket(context: np.ndarray, spacing: float = 0.04) -> bool:
    centres, free = free_grid(context, spacing)
    return bool(np.any(in_pocket_many(centres[free], context)))


SUBSTEPS = 10
"""Points checked along each axis move (a link's inflated tip is the thinnest thing the block can meet)."""
BISECTIONS = 24
CONTACT_GAP = 1e-5
"""Distance kept from a link the block is stopped at, so float32 rounding cannot enter it."""


def move_block(context: np.ndarray, position: np.ndarray, move: np.ndarray) -> np.ndarray:
    """The block's new centre after a displacement: x first, then y, each stopped at the first contact
    with a link (so the block slides along the obstacle) and at the table's edge."""
    position = np.asarray(position, np.float64).copy()
    for axis in range(2):
        position = _move_along(context, position, axis, float(move[axis]))
    return position.astype(np.float32)


def _move_along(context: np.ndarray, position: np.ndarray, axis: int, move: float) -> np.ndarray:
    target = float(np.clip(position[axis] + move, -STATE_LIMIT, STATE_LIMIT))
    span = target - position[axis]
    if span == 0.0:
        return position

    def at(fraction: float | np.ndarray) -> np.ndarray:
        points = np.repeat(position[None], np.size(fraction), axis=0)
        points[:, axis] = position[axis] + np.atleast_1d(fraction) * span
        return points

    fractions = np.linspace(0.0, 1.0, SUBSTEPS + 1)[1:]
    hit = overlaps_many(at(fractions), context)
    if not hit.any():
        return at(1.0)[0]
    first = int(np.argmax(hit))
    low, high = (fractions[first - 1] if first else 0.0), fractions[first]
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        if overlaps_many(at(middle), context)[0]:
            high = middle
        else:
            low = middle
    stopped = at(max(0.0, low - CONTACT_GAP / abs(span)))[0]
    if overlaps(context, stopped.astype(np.float32)):
        return position
    return stopped
