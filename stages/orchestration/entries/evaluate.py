"""`evaluate`: the cell's methods on its domain's held-out tasks."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry

if TYPE_CHECKING:
    import torch


def needs(cell: Cell) -> tuple[str, ...]:
    extra = tuple(f"train-{need}" for need in ("classifier", "video") if need in cell.needs)
    return ("collect", *cell.cvae_stage, "train-cpc", "train-inverse", *extra)


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    from stages.evaluation.evaluate import evaluation_spec

    return evaluation_spec(cell.tasks, cell.models(inputs), cell.pipeline.settings, cell.chosen)[0]


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.evaluation.evaluate import evaluate

    settings = cell.pipeline.settings
    return evaluate(store, cell.tasks, cell.models(inputs), settings, device, force, methods=cell.chosen)


ENTRY = StageEntry("evaluate", needs=needs, spec=spec, run=run)
