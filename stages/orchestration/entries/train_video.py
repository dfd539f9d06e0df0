"""`train-video`: Visual Foresight's video predictor, for the methods that use one."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome, StageSpec
from stages.orchestration.cell import Cell, Inputs
from stages.orchestration.registry import StageEntry
from stages.settings.specs import video_spec

if TYPE_CHECKING:
    import torch


def spec(cell: Cell, inputs: Inputs) -> StageSpec:
    dataset = inputs["collect"]
    return video_spec(dataset, cell.video, cell.seed, cell.pipeline.window(dataset, cell.video))


def run(cell: Cell, store: Store, inputs: Inputs, device: torch.device, force: bool) -> StageOutcome:
    from stages.training.train_video import train_video

    return train_video(cell.training(store, device, force), inputs["collect"], cell.video)


ENTRY = StageEntry(
    "train-video",
    needs=lambda cell: ("collect",),
    spec=spec,
    run=run,
    wanted=lambda cell: "video" in cell.needs,
)
