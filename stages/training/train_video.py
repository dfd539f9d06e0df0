"""`htm train-video`: the action-conditioned video predictor that Visual Foresight plans with."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import torch

from stages.core.config import VideoConfig
from stages.data.datasets import Frames, float_images
from stages.nets.video import VideoPredictor
from stages.settings.specs import video_spec
from stages.training import distributed
from stages.training.network_stage import NetworkRecipe, train_network


def video_batch(
    frames: Frames,
    rollout: int,
    rng: np.random.Generator,
    n: int,
    device: torch.device,
    rows: slice = slice(None),
) -> tuple[torch.Tensor, ...]:
    """(first frame, context, actions (n, T), the T frames after them) of the `rows` of n drawn,
    T = min(rollout, actions per trajectory)."""
    steps = min(rollout, frames.length)
    c = frames.sample_contexts(rng, n)[rows]
    j = rng.integers(frames.n_trajectories, size=n)[rows]
    t = rng.integers(frames.length - steps + 1, size=n)[rows]
    times = t[:, None] + np.arange(steps + 1)[None]
    sequence = frames.observations[c[:, None], j[:, None], times]
    actions = frames.actions[c[:, None], j[:, None], times[:, :-1]]
    return (
        float_images(sequence[:, 0], device),
        float_images(frames.contexts[c], device),
        actions.to(device),
        float_images(sequence[:, 1:], device),
    )


def video_step(
    model: VideoPredictor, frames: Frames, config: VideoConfig, device: torch.device
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        mine = distributed.share(config.batch_size, "--batch-size")
        first, context, actions, future = video_batch(
            frames, config.rollout, rng, config.batch_size, device, mine
        )
        return ((model(first, context, actions).float() - future) ** 2).flatten(2).sum(2).mean()

    return step


@torch.no_grad()
def held_out_error(
    model: VideoPredictor, frames: Frames, config: VideoConfig, device: torch.device
) -> dict[str, float]:
    """Mean squared pixel error of the last predicted frame of a fixed batch of rollouts."""
    first, context, actions, future = video_batch(
        frames, config.rollout, np.random.default_rng(777), 128, device
    )
    error = float(((model(first, context, actions)[:, -1] - future[:, -1]) ** 2).mean())
    return {"final_frame_mse": round(error, 5)}


def new_video_model(config: VideoConfig, frames: Frames, device: torch.device) -> VideoPredictor:
    meta = frames.metadata
    model = VideoPredictor(
        config.image_size, config.channels, meta["action_dim"], meta["action_bound"], config.latent_dim
    )
    return model.to(device)


VIDEO = NetworkRecipe("train-video", video_spec, new_video_model, video_step, held_out_error)


train_video = partial(train_network, VIDEO)
"""`train_video(run, dataset, config)`."""
