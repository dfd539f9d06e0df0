from __future__ import annotations

import pytest

from stages.domains import pool as pool_module
from stages.domains.pool import DomainPool


class FakeDomain:
    def __init__(self, name: str) -> None:
        self.name, self.closed = name, False

    def close(self) -> None:
        self.closed = True


def test_each_domain_is_built_once_and_every_one_is_closed(monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[FakeDomain] = []

    def make(name: str) -> FakeDomain:
        built.append(FakeDomain(name))
        return built[-1]

    monkeypatch.setattr(pool_module, "make_domain", make)
    with DomainPool() as pool:
        first = pool.get("wall")
        assert pool.get("wall") is first
        pool.get("insertion")
        assert [d.name for d in built] == ["wall", "insertion"]
        assert not any(d.closed for d in built)
    assert all(d.closed for d in built)


def test_domains_are_closed_when_the_block_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    built: list[FakeDomain] = []
    monkeypatch.setattr(pool_module, "make_domain", lambda name: built.append(FakeDomain(name)) or built[-1])
    with pytest.raises(RuntimeError, match="task failed"), DomainPool() as pool:
        pool.get("arm")
        raise RuntimeError("task failed")
    assert built[0].closed
