"""The arm simulator, built once per test module."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from stages.domains.arm.domain import ArmDomain


@pytest.fixture(scope="module")
def arm() -> Iterator[ArmDomain]:
    domain = ArmDomain()
    yield domain
    domain.close()
