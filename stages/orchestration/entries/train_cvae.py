"""`train-cvae`: p(o | c), for a domain that hallucinates its graph's nodes."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import ArtifactInfo, Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.settings.specs import cvae_spec
from stages.training.cvae_collapse import standing_cvae

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    p, dataset = cell.pipeline, inputs["collect"]
    return cvae_spec(dataset, p.cvae, cell.seed, p.window(dataset, p.cvae))


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.training.train_cvae import train_cvae

    p = cell.pipeline
    return train_cvae(cell.training(store, device, force), inputs["collect"], p.cvae)


def standing(cell: Cell, store: Store, inputs: Inputs) -> ArtifactInfo | None:
    """The CVAE trained under the key, or the float32 one trained after it collapsed in bfloat16."""
    p, dataset = cell.pipeline, inputs["collect"]
    return standing_cvae(store, dataset, p.cvae, cell.seed, p.window(dataset, p.cvae))


ENTRY = StageEntry(
    "train-cvae",
    needs=lambda cell: ("collect",),
    spec=spec,
    run=run,
    wanted=lambda cell: cell.pipeline.trains_cvae,
    standing=standing,
)
