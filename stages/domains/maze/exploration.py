"""How training trajectories explore a maze.

The ball keeps its momentum, so independent uniform forces, drawn anew every step, mostly cancel and it
jitters near its start. The exploration used for data (`waypoints`) drives the ball along the shortest way
to a random free cell, then to another, with a proportional-derivative force plus noise; it is rehearsed
on the simulator from the trajectory's start and undone, and the forces it used are the trajectory's
actions, which replayed from the same start retrace it. `held` keeps uniform forces for a geometric number
of steps. docs/experiments/2026-12-18-maze-exploration.md compares them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from stages.domains.maze.layout import Cell, cell_centre, cell_of, free_cells, path_lengths

if TYPE_CHECKING:
    from stages.domains.maze.domain import MazeDomain

GAIN = 3.0
"""Force per metre from the ball to its next waypoint."""
DAMPING = 0.3
"""Force per metre per second of the ball's velocity, against it."""
NOISE = 0.3
"""Standard deviation of the Gaussian noise added to each force component."""
REACHED = 0.45
"""A waypoint counts as passed within this distance of the ball."""
HOLD_MEAN = 4.0
"""Mean number of steps `held` keeps a force."""

Policy = Callable[["MazeDomain", np.random.Generator, int], np.ndarray]


def uniform(domain: MazeDomain, rng: np.random.Generator, length: int) -> np.ndarray:
    """Independent uniform forces, one per step."""
    return rng.uniform(-1.0, 1.0, size=(length, 2)).astype(np.float32)


def held(domain: MazeDomain, rng: np.random.Generator, length: int) -> np.ndarray:
    """Uniform forces, each kept for a geometric number of steps of mean HOLD_MEAN."""
    out = np.empty((length, 2), np.float32)
    current = rng.uniform(-1.0, 1.0, size=2)
    for t in range(length):
        if t > 0 and rng.random() < 1.0 / HOLD_MEAN:
            current = rng.uniform(-1.0, 1.0, size=2)
        out[t] = current
    return out


def route(maze_map: np.ndarray, source: Cell, target: Cell) -> list[Cell]:
    """The cells of a shortest way from source to target, both included (empty when none)."""
    lengths = path_lengths(maze_map, target)
    if source not in lengths:
        return []
    cells = [source]
    while cells[-1] != target:
        i, j = cells[-1]
        steps = [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)]
        cells.append(next(c for c in steps if lengths.get(c) == lengths[cells[-1]] - 1))
    return cells


def _random_route(maze_map: np.ndarray, xy: np.ndarray, rng: np.random.Generator) -> list[np.ndarray]:
    """Waypoints (cell centres) along the shortest way from the ball's cell to a random free cell."""
    here = cell_of(maze_map, xy)
    cells = free_cells(maze_map)
    if here is None or len(cells) < 2:
        return []
    target = cells[int(rng.integers(len(cells)))]
    return [cell_centre(maze_map, cell) for cell in route(maze_map, here, target)[1:]]


def waypoints(domain: MazeDomain, rng: np.random.Generator, length: int) -> np.ndarray:
    """Forces that chase the waypoints of one random destination after another (see the module's text)."""
    maze_map, scene = domain.maze_map, domain.scene
    out = np.empty((length, 2), np.float32)
    state = domain.state.astype(np.float64)
    ahead: list[np.ndarray] = []
    with scene.rehearsal():
        for t in range(length):
            while ahead and np.linalg.norm(ahead[0] - state[:2]) < REACHED:
                ahead.pop(0)
            if not ahead:
                ahead = _random_route(maze_map, state[:2], rng)
            target = ahead[0] if ahead else state[:2]
            force = GAIN * (target - state[:2]) - DAMPING * state[2:] + rng.normal(0.0, NOISE, size=2)
            out[t] = np.clip(force, -1.0, 1.0)
            state = domain.from_sim(*scene.step(out[t], domain.action_repeat)).astype(np.float64)
    return out


POLICIES: dict[str, Policy] = {"uniform": uniform, "held": held, "waypoints": waypoints}
DEFAULT = "waypoints"


def visited_cells(domain: MazeDomain, states: np.ndarray) -> set[Cell]:
    """The cells the ball's positions (..., 4) fall in."""
    maze_map = domain.maze_map
    cells = (cell_of(maze_map, xy) for xy in np.asarray(states)[..., :2].reshape(-1, 2))
    return {cell for cell in cells if cell is not None}


def coverage(
    domain: MazeDomain, policy: str, contexts: int, trajectories: int, length: int, seed: int = 0
) -> tuple[float, float]:
    """(mean share of a context's free cells one trajectory visits, mean share all of a context's
    trajectories visit), for trajectories drawn as `htm collect` draws them (its random streams, its
    start states) with the exploration `policy`."""
    from stages.core.seeds import context_rng

    per_trajectory, per_context = [], []
    for index in range(contexts):
        rng = context_rng(seed, index)
        context = domain.sample_context(rng)
        union: set[Cell] = set()
        for _ in range(trajectories):
            domain.reset(context, domain.sample_state(context, rng))
            states = [domain.state]
            states += [domain.step(action) for action in POLICIES[policy](domain, rng, length)]
            cells = visited_cells(domain, np.stack(states))
            per_trajectory.append(len(cells) / len(free_cells(domain.maze_map)))
            union |= cells
        per_context.append(len(union) / len(free_cells(domain.maze_map)))
    return float(np.mean(per_trajectory)), float(np.mean(per_context))
