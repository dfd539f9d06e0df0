"""One simulator per domain for a run of many tasks, built on first use and closed at the end."""

from __future__ import annotations

from types import TracebackType

from stages.domains import make_domain
from stages.domains.base import Domain


class DomainPool:
    """`with DomainPool() as pool: pool.get("wall")`: each domain's simulator is built once, on first use,
    and every one is closed when the block ends."""

    def __init__(self) -> None:
        self._domains: dict[str, Domain] = {}

    def get(self, name: str) -> Domain:
        if name not in self._domains:
            self._domains[name] = make_domain(name)
        return self._domains[name]

    def close(self) -> None:
        for domain in self._domains.values():
            domain.close()
        self._domains.clear()

    def __enter__(self) -> DomainPool:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None
    ) -> None:
        self.close()
