"""`collect`: the cell's dataset."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.settings.specs import collect_spec

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    return collect_spec(cell.domain, cell.pipeline.collect, cell.seed)


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.data.collect import collect

    return collect(store, cell.domain, cell.pipeline.collect, cell.seed, force, cell.workers)


ENTRY = StageEntry("collect", needs=lambda cell: (), spec=spec, run=run)
