"""`htm sweep`: the comparison grid (domains x seeds, each with the methods it supports) as the cached stages
it is made of. A cell is one domain and seed: its collection, its networks and one evaluation of all its
methods. Every stage's result is an artifact of the store, so a sweep killed and started again reruns only
what is missing, and the same grid gives the same artifact ids however its cells are scheduled."""

from __future__ import annotations

from dataclasses import dataclass

from stages.methods import get_method, unsupported
from stages.orchestration.cell import Cell


@dataclass(frozen=True)
class Sweep:
    """The grid: every domain with every seed, each evaluated with the methods it supports."""

    domains: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    preset: str
    n_tasks: int | None = None
    precision: str = "fp32"

    def methods_for(self, domain: str) -> tuple[str, ...]:
        return tuple(name for name in self.methods if unsupported(get_method(name), domain) is None)

    def skipped(self) -> list[str]:
        """One line per method that a domain of the grid does not support."""
        return [
            f"skipped {name} on {domain}: {reason}"
            for domain in self.domains
            for name in self.methods
            if (reason := unsupported(get_method(name), domain))
        ]

    def cells(self) -> list[Cell]:
        return [
            Cell.of(domain, seed, methods, self.preset, self.n_tasks, self.precision)
            for domain in self.domains
            if (methods := self.methods_for(domain))
            for seed in self.seeds
        ]


__all__ = ["Cell", "Sweep"]
