"""`train-cpc`: the energy model."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.settings.specs import cpc_spec

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    p, dataset = cell.pipeline, inputs["collect"]
    return cpc_spec(dataset, inputs.get("train-cvae"), p.cpc, cell.seed, p.window(dataset, p.cpc))


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.training.train_cpc import train_cpc

    p = cell.pipeline
    cvae = inputs.get("train-cvae")
    return train_cpc(cell.training(store, device, force), inputs["collect"], cvae, p.cpc)


ENTRY = StageEntry("train-cpc", needs=lambda cell: ("collect", *cell.cvae_stage), spec=spec, run=run)
