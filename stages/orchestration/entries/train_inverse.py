"""`train-inverse`: the inverse model that follows plans."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.settings.specs import inverse_spec

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    p, dataset = cell.pipeline, inputs["collect"]
    return inverse_spec(dataset, p.inverse, cell.seed, p.window(dataset, p.inverse))


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.training.train_inverse import train_inverse

    p = cell.pipeline
    return train_inverse(cell.training(store, device, force), inputs["collect"], p.inverse)


ENTRY = StageEntry("train-inverse", needs=lambda cell: ("collect",), spec=spec, run=run)
