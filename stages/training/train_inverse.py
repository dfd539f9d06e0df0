"""`htm train-inverse`: the inverse model a = pi(o, o_target, c) that follows a visual plan."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch import nn

from artifacts.store import ArtifactInfo, Store
from stages.core.config import NO_BUDGET, InverseConfig, MemoryConfig
from stages.core.precision import prepare, resolved
from stages.core.runner import StageOutcome, Work, Writer, run_stage
from stages.core.specs import inverse_spec
from stages.data.datasets import Frames, float_images, load_frames
from stages.data.window import plan_window
from stages.nets.inverse import InverseModel
from stages.training.loop import model_writer, train_stage


def inverse_batch(
    frames: Frames,
    config: InverseConfig,
    rng: np.random.Generator,
    n: int,
    bound: float,
    device: torch.device,
) -> tuple[torch.Tensor, ...]:
    """(obs, target, context, label): the label is the summed action of the k steps, clipped."""
    c, j, t, k = frames.sample_index(rng, n, config.max_k)
    steps = torch.arange(frames.length)
    mask = (steps[None] >= torch.as_tensor(t)[:, None]) & (steps[None] < torch.as_tensor(t + k)[:, None])
    summed = (frames.actions[c, j] * mask[..., None]).sum(1).clamp(-bound, bound)
    return (
        float_images(frames.observations[c, j, t], device),
        float_images(frames.observations[c, j, t + k], device),
        float_images(frames.contexts[c], device),
        summed.to(device),
    )


def inverse_step(
    model: InverseModel, frames: Frames, config: InverseConfig, device: torch.device
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    bound = model.action_bound

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        obs, target, context, label = inverse_batch(frames, config, rng, config.batch_size, bound, device)
        if model.bins:
            logits = model.logits(obs, target, context)
            return nn.functional.cross_entropy(logits.flatten(0, 1), model.bin_of(label).flatten())
        return ((model(obs, target, context).float() - label) ** 2).mean() / bound**2

    return step


@torch.no_grad()
def held_out_error(model: InverseModel, frames: Frames, config: InverseConfig, device: torch.device) -> float:
    """Mean absolute action error on a fixed batch, as a fraction of the action bound."""
    obs, target, context, label = inverse_batch(
        frames, config, np.random.default_rng(777), 512, model.action_bound, device
    )
    return float((model(obs, target, context) - label).abs().mean()) / model.action_bound


def train_inverse(
    store: Store,
    dataset: ArtifactInfo,
    config: InverseConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
    memory: MemoryConfig = NO_BUDGET,
) -> StageOutcome:
    config = resolved(config, device.type)
    window = plan_window(dataset, config.image_size, memory)
    spec = inverse_spec(dataset, config, seed, window)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size, window)
        meta = frames.metadata
        torch.manual_seed(seed)
        model = InverseModel(
            config.image_size, config.channels, meta["action_dim"], meta["action_bound"], config.action_bins
        )
        prepare(model.to(device), config.precision)
        step = inverse_step(model, frames, config, device)
        result = train_stage(model, step, config, seed, work, "train-inverse", frames.at_update)
        work.summary = {
            "action_error": round(held_out_error(model, frames, config, device), 4),
            "resumed_from_epoch": result.resumed_from_epoch,
        }

        return model_writer(model, result)

    return run_stage(store, spec, compute, force=force)
