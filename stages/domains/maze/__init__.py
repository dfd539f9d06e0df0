"""The maze domain: Gymnasium-Robotics' PointMaze ball pushed through a random maze whose map is the
context."""

from __future__ import annotations

from typing import TYPE_CHECKING

from stages.domains.maze.scores import agent_pixel
from stages.domains.maze.spec import SPEC

if TYPE_CHECKING:
    from stages.domains.base import Domain


def make_domain() -> Domain:
    from stages.domains.maze.domain import MazeDomain

    return MazeDomain()


__all__ = ["SPEC", "agent_pixel", "make_domain"]
