"""`htm train-inverse`: the inverse model a = pi(o, o_target, c) that follows a visual plan."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import torch
from torch import nn

from stages.core.config import InverseConfig, encoder_channels
from stages.data.datasets import Frames, float_images
from stages.nets.inverse import InverseModel
from stages.settings.specs import inverse_spec
from stages.training import distributed
from stages.training.network_stage import NetworkRecipe, train_network


def inverse_batch(
    frames: Frames,
    config: InverseConfig,
    rng: np.random.Generator,
    n: int,
    bound: float,
    device: torch.device,
    rows: slice = slice(None),
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor | None]:
    """(obs, target, context, label, previous) of the `rows` of n drawn: the label is the summed action of
    the k steps, clipped; previous is the observation a step before obs (obs itself at a trajectory's
    start), read only with `config.history` (None without)."""
    c, j, t, k = (part[rows] for part in frames.sample_index(rng, n, config.max_k))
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
    model: InverseModel, frames: Frames, config: InverseConfig, device: torch.device
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    bound = model.action_bound

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        n = config.batch_size
        mine = distributed.share(n, "--batch-size")
        obs, target, context, label, previous = inverse_batch(frames, config, rng, n, bound, device, mine)
        if model.bins:
            logits = model.logits(obs, target, context, previous)
            return nn.functional.cross_entropy(logits.flatten(0, 1), model.bin_of(label).flatten())
        return ((model(obs, target, context, previous).float() - label) ** 2).mean() / bound**2

    return step


@torch.no_grad()
def held_out_error(
    model: InverseModel, frames: Frames, config: InverseConfig, device: torch.device
) -> dict[str, float]:
    """Mean absolute action error on a fixed batch, as a fraction of the action bound."""
    obs, target, context, label, previous = inverse_batch(
        frames, config, np.random.default_rng(777), 512, model.action_bound, device
    )
    error = float((model(obs, target, context, previous) - label).abs().mean()) / model.action_bound
    return {"action_error": round(error, 4)}


def new_inverse_model(config: InverseConfig, frames: Frames, device: torch.device) -> InverseModel:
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
    )
    return model.to(device)


INVERSE = NetworkRecipe("train-inverse", inverse_spec, new_inverse_model, inverse_step, held_out_error)


train_inverse = partial(train_network, INVERSE)
"""`train_inverse(run, dataset, config)`."""
