"""`train-classifier`: SPTM's connectivity classifier, for the methods that use one."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    from stages.training.train_classifier import classifier_recipe

    dataset = inputs["collect"]
    window = cell.pipeline.window(dataset, cell.classifier)
    return classifier_recipe(inputs.get("train-cvae")).spec(dataset, cell.classifier, cell.seed, window)


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.training.train_classifier import train_classifier

    cvae = inputs.get("train-cvae")
    return train_classifier(cell.training(store, device, force), inputs["collect"], cvae, cell.classifier)


ENTRY = StageEntry(
    "train-classifier",
    needs=lambda cell: ("collect", *cell.cvae_stage),
    spec=spec,
    run=run,
    wanted=lambda cell: "classifier" in cell.needs,
)
