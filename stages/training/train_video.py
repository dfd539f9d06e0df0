"""`htm train-video`: the action-conditioned video predictor that Visual Foresight plans with."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from artifacts.store import ArtifactInfo, Store
from stages.core.config import NO_BUDGET, MemoryConfig, VideoConfig
from stages.core.precision import prepare, resolved
from stages.core.runner import StageOutcome, Work, Writer, run_stage
from stages.core.specs import video_spec
from stages.data.datasets import Frames, float_images, load_frames
from stages.data.window import plan_window
from stages.nets.video import VideoPredictor
from stages.training.loop import model_writer, train_stage


def video_batch(
    frames: Frames, rollout: int, rng: np.random.Generator, n: int, device: torch.device
) -> tuple[torch.Tensor, ...]:
    """(first frame, context, actions (n, T), the T frames after them), T = min(rollout, actions per
    trajectory)."""
    steps = min(rollout, frames.length)
    c = frames.sample_contexts(rng, n)
    j = rng.integers(frames.n_trajectories, size=n)
    t = rng.integers(frames.length - steps + 1, size=n)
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
        first, context, actions, future = video_batch(frames, config.rollout, rng, config.batch_size, device)
        return ((model(first, context, actions).float() - future) ** 2).flatten(2).sum(2).mean()

    return step


@torch.no_grad()
def held_out_error(model: VideoPredictor, frames: Frames, config: VideoConfig, device: torch.device) -> float:
    """Mean squared pixel error of the last predicted frame of a fixed batch of rollouts."""
    first, context, actions, future = video_batch(
        frames, config.rollout, np.random.default_rng(777), 128, device
    )
    return float(((model(first, context, actions)[:, -1] - future[:, -1]) ** 2).mean())


def train_video(
    store: Store,
    dataset: ArtifactInfo,
    config: VideoConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
    memory: MemoryConfig = NO_BUDGET,
) -> StageOutcome:
    config = resolved(config, device.type)
    window = plan_window(dataset, config.image_size, memory)
    spec = video_spec(dataset, config, seed, window)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size, window)
        meta = frames.metadata
        torch.manual_seed(seed)
        model = VideoPredictor(
            config.image_size, config.channels, meta["action_dim"], meta["action_bound"], config.latent_dim
        )
        prepare(model.to(device), config.precision)
        step = video_step(model, frames, config, device)
        result = train_stage(model, step, config, seed, work, "train-video", frames.at_update)
        work.summary = {
            "final_frame_mse": round(held_out_error(model, frames, config, device), 5),
            "resumed_from_epoch": result.resumed_from_epoch,
        }
        return model_writer(model, result)

    return run_stage(store, spec, compute, force=force)
