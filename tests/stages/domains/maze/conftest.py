"""One maze simulator for the module that asks for it."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from stages.domains.maze.domain import MazeDomain


@pytest.fixture(scope="module")
def domain() -> Iterator[MazeDomain]:
    maze = MazeDomain()
    yield maze
    maze.close()
