"""The stages that `htm run` and `htm sweep` chain, one entry each: which stages it needs, its identity
(cache key) from their artifacts, how to compute it, and what stands cached. Adding a stage to the chain is
its entry's module (`entries/<stage>.py`, with its `ENTRY`) and one line of `STAGES`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from artifacts.store import ArtifactInfo, Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs

if TYPE_CHECKING:
    import torch


@dataclass(frozen=True)
class StageEntry:
    name: str
    needs: Callable[[Cell], tuple[str, ...]]
    """The stages whose artifacts it reads (each listed before it in `STAGES`)."""
    spec: Callable[[Cell, Inputs], StageSpec]
    run: Callable[[Cell, Store, Inputs, torch.device, bool], StageOutcome]
    """Computes the artifact, or finds it cached unless forced."""
    wanted: Callable[[Cell], bool] = lambda cell: True
    """Whether the cell has this stage at all (a CVAE only where the domain hallucinates)."""
    standing: Callable[[Cell, Store, Inputs], ArtifactInfo | None] | None = None
    """The artifact that stands for the stage in the store (None: the one under its spec's key)."""

    def found(self, cell: Cell, store: Store, inputs: Inputs) -> ArtifactInfo | None:
        if self.standing is not None:
            return self.standing(cell, store, inputs)
        spec = self.spec(cell, inputs)
        return store.find(spec.kind, spec.key)


STAGES = (
    "collect",
    "train_cvae",
    "train_cpc",
    "train_inverse",
    "train_classifier",
    "train_video",
    "build_memory",
    "evaluate",
)
"""The entry modules under `stages.orchestration.entries`, in an order that puts each after those it needs."""


def _entries() -> tuple[StageEntry, ...]:
    from importlib import import_module

    return tuple(import_module(f"stages.orchestration.entries.{name}").ENTRY for name in STAGES)


def stages_of(cell: Cell) -> dict[str, StageEntry]:
    """The cell's stages, in an order that runs each after those it needs."""
    return {entry.name: entry for entry in _entries() if entry.wanted(cell)}


def stage_needs(cell: Cell) -> dict[str, tuple[str, ...]]:
    """Each of the cell's stages and the stages it needs, in an order that runs each after those."""
    return {name: entry.needs(cell) for name, entry in stages_of(cell).items()}


def cell_status(store: Store, cell: Cell) -> dict[str, ArtifactInfo | None]:
    """Each stage's cached artifact, or None where it is still to run (or a stage it needs is)."""
    found: Inputs = {}
    status: dict[str, ArtifactInfo | None] = {}
    for name, entry in stages_of(cell).items():
        info = entry.found(cell, store, found) if all(n in found for n in entry.needs(cell)) else None
        status[name] = info
        if info is not None:
            found[name] = info
    return status


def run_cell(store: Store, cell: Cell, device: torch.device, force: bool = False) -> dict[str, StageOutcome]:
    """Every stage of the cell in order, each reusing its cached artifact unless forced."""
    inputs: Inputs = {}
    outcomes: dict[str, StageOutcome] = {}
    for name, entry in stages_of(cell).items():
        outcomes[name] = entry.run(cell, store, inputs, device, force)
        inputs[name] = outcomes[name].info
    return outcomes
