"""`htm train-inverse`: the inverse model a = pi(o, o_target, c) that follows a visual plan."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial

import numpy as np
import torch
from torch import nn

from artifacts.store import ArtifactInfo
from stages.core.config import InverseConfig, encoder_channels
from stages.core.runner import StageOutcome
from stages.data.datasets import Frames, float_images
from stages.domains import kinds_of_frame
from stages.nets.inverse import InverseModel
from stages.settings.specs import inverse_spec
from stages.training import distributed
from stages.training.frame_kinds import FrameKinds
from stages.training.network_stage import NetworkRecipe, train_network
from stages.training.training_run import TrainingRun

Index = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(context, trajectory, time, steps ahead) of each transition drawn."""


def inverse_batch(
    frames: Frames,
    config: InverseConfig,
    rng: np.random.Generator,
    n: int,
    bound: float,
    device: torch.device,
    rows: slice = slice(None),
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """(obs, target, context, label, previous) of the `rows` of n drawn (`batch_at`)."""
    return batch_at(frames, config, draw(frames, config, rng, n, rows), bound, device)


def draw(
    frames: Frames, config: InverseConfig, rng: np.random.Generator, n: int, rows: slice = slice(None)
) -> Index:
    """The `rows` of n transitions drawn, their targets 1..max_k steps ahead."""
    c, j, t, k = frames.sample_index(rng, n, config.max_k)
    return c[rows], j[rows], t[rows], k[rows]


def batch_at(
    frames: Frames, config: InverseConfig, index: Index, bound: float, device: torch.device
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """(obs, target, context, label, previous) of those transitions: the label is the summed action of
    the k steps, clipped; previous is the observation a step before obs (obs itself at a trajectory's
    start), read only with `config.history` (None without)."""
    c, j, t, k = index
    steps = torch.arange(frames.length)
    mask = (steps[None] >= torch.as_tensor(t)[:, None]) & (steps[None] < torch.as_tensor(t + k)[:, None])
    summed = (frames.actions[c, j] * mask[..., None]).sum(1).clamp(-bound, bound)
    return (
        float_images(frames.observations[c, j, t], device),
        float_images(frames.observations[c, j, t + k], device),
        float_images(frames.contexts[c], device),
        summed.to(device),
        float_images(frames.observations[c, j, np.maximum(t - 1, 0)], device) if config.history else None,
    )


def inverse_step(
    model: InverseModel,
    frames: Frames,
    config: InverseConfig,
    device: torch.device,
    kinds: FrameKinds | None = None,
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    """One update's loss; with `kinds`, the kind head's loss on the same observations and targets is added."""
    bound = model.action_bound

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        n = config.batch_size
        mine = distributed.share(n, "--batch-size")
        index = draw(frames, config, rng, n, mine)
        obs, target, context, label, previous = batch_at(frames, config, index, bound, device)
        if model.bins:
            logits = model.logits(obs, target, context, previous)
            loss = nn.functional.cross_entropy(logits.flatten(0, 1), model.bin_of(label).flatten())
        else:
            loss = ((model(obs, target, context, previous).float() - label) ** 2).mean() / bound**2
        if kinds is None:
            return loss
        return loss + kinds.loss(model, torch.cat([obs, target]), *kinds.of_ends(index))

    return step


@torch.no_grad()
def held_out_error(
    model: InverseModel,
    frames: Frames,
    config: InverseConfig,
    device: torch.device,
    kinds: FrameKinds | None = None,
) -> dict[str, float]:
    """Mean absolute action error on a fixed batch, as a fraction of the action bound; with `kinds`, the
    kind head's accuracy on the trajectories it did not train on."""
    obs, target, context, label, previous = inverse_batch(
        frames, config, np.random.default_rng(777), 512, model.action_bound, device
    )
    error = float((model(obs, target, context, previous) - label).abs().mean()) / model.action_bound
    return {
        "action_error": round(error, 4),
        **({} if kinds is None else kinds.held_out(model, frames, device)),
    }


def new_inverse_model(
    config: InverseConfig, frames: Frames, device: torch.device, kind_classes: int = 0
) -> InverseModel:
    meta = frames.metadata
    model = InverseModel(
        config.image_size,
        encoder_channels(config),
        meta["action_dim"],
        meta["action_bound"],
        config.action_bins,
        config.encoder,
        config.keypoints,
        config.history,
        config.keypoint_channels,
        kind_classes,
    )
    return model.to(device)


INVERSE = NetworkRecipe("train-inverse", inverse_spec, new_inverse_model, inverse_step, held_out_error)


def train_inverse(run: TrainingRun, dataset: ArtifactInfo, config: InverseConfig) -> StageOutcome:
    """The inverse model; with `config.kind_head`, its kind head beside it, on the domain's kinds of frame."""
    if not config.kind_head:
        return train_network(INVERSE, run, dataset, config)
    kinds = FrameKinds.read(dataset, kinds_of_frame(dataset.domain, "--kind-head"))
    recipe = dataclasses.replace(
        INVERSE,
        build=partial(new_inverse_model, kind_classes=kinds.classes),
        step=partial(inverse_step, kinds=kinds),
        held_out=partial(held_out_error, kinds=kinds),
    )
    return train_network(recipe, run, dataset, config)
