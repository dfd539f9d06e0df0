"""A training stage of one network on a dataset: the frames at the network's size, a seeded network, the
shared resumable loop, and a held-out figure in the artifact's summary."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np
import torch

from artifacts.store import ArtifactInfo
from stages.core.precision import prepare, resolved
from stages.core.runner import StageOutcome, StageSpec, Work, Writer
from stages.core.window import Window, plan_window
from stages.data.datasets import Frames, load_frames
from stages.training.loop import model_writer, train_stage
from stages.training.parallel_stage import run_training_stage
from stages.training.training_run import TrainingRun

Net = TypeVar("Net", bound=torch.nn.Module)
Step = Callable[[np.random.Generator, float], torch.Tensor]
"""One update's loss, given the run's generator and the fraction of training done."""


@dataclass(frozen=True)
class NetworkRecipe(Generic[Net]):
    """What differs between the training stages: each callable takes the stage's resolved config."""

    label: str
    """The stage's name, shown on its progress bar (`train-inverse`)."""
    spec: Callable[[ArtifactInfo, Any, int, Window | None], StageSpec]
    """The artifact's identity from the dataset, config, seed and memory window."""
    build: Callable[[Any, Frames, torch.device], Net]
    """The untrained network on the device (after the seed is set)."""
    step: Callable[[Net, Frames, Any, torch.device], Step]
    held_out: Callable[[Net, Frames, Any, torch.device], dict[str, float]]
    """Figures of the trained network on held-out batches, for the artifact's summary."""


def train_network(
    recipe: NetworkRecipe[Net], run: TrainingRun, dataset: ArtifactInfo, config: Any
) -> StageOutcome:
    seed, device = run.seed, run.device
    config = resolved(config, device.type)
    window = plan_window(dataset, config.image_size, run.memory)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size, window)
        torch.manual_seed(seed)
        model = recipe.build(config, frames, device)
        prepare(model, config.precision)
        step = recipe.step(model, frames, config, device)
        result = train_stage(model, step, config, seed, work, recipe.label, frames.at_update)
        work.summary = {
            **recipe.held_out(model, frames, config, device),
            "resumed_from_epoch": result.resumed_from_epoch,
        }
        return model_writer(model, result)

    spec = recipe.spec(dataset, config, seed, window)
    return run_training_stage(run.store, spec, compute, device, force=run.force)
