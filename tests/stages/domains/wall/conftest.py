"""The wall simulator, built once per test module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from stages.domains.wall.domain import WallDomain


@pytest.fixture(scope="module")
def domain() -> Iterator[WallDomain]:
    wall = WallDomain()
    yield wall
    wall.close()
