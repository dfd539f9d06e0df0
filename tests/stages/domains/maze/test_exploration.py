from __future__ import annotations

from stages.domains.maze.domain import MazeDomain
from stages.domains.maze.exploration import DEFAULT, coverage


def test_the_default_exploration_covers_more_of_a_maze_than_uniform_forces(domain: MazeDomain) -> None:
    explored, _ = coverage(domain, DEFAULT, contexts=6, trajectories=4, length=25, seed=1)
    jittered, _ = coverage(domain, "uniform", contexts=6, trajectories=4, length=25, seed=1)
    assert explored > 1.2 * jittered
