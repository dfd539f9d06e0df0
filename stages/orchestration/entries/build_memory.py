"""`build-memory`: the memory graph over every frame, for a preset that plans on one (the arm's quick)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.planning.build_memory import memory_spec

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    return memory_spec(inputs["collect"], inputs["train-cpc"], cell.pipeline.settings.graph)


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.planning.build_memory import build_memory

    graph = cell.pipeline.settings.graph
    return build_memory(store, inputs["collect"], inputs["train-cpc"], graph, device, force)


ENTRY = StageEntry(
    "build-memory",
    needs=lambda cell: ("collect", "train-cpc"),
    spec=spec,
    run=run,
    wanted=lambda cell: cell.pipeline.settings.graph.memory,
)
