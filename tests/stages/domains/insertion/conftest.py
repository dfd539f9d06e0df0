"""The insertion simulator, built once per test module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from stages.domains.insertion.domain import InsertionDomain


@pytest.fixture(scope="module")
def domain() -> Iterator[InsertionDomain]:
    made = InsertionDomain()
    yield made
    made.close()
