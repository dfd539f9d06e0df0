"""Images drawn once per training context for the energy model: CVAE samples and reconstructions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from stages.core import progress
from stages.core.config import CpcConfig
from stages.data.datasets import Frames, float_images
from stages.nets.cvae import CVAE

HELD_OUT_PER_CONTEXT = 16


@dataclass(frozen=True)
class Banks:
    """Images drawn once per training context (uint8 (C, n, 3, h, w)): CVAE prior samples, CVAE
    reconstructions of real frames for training the plausibility head, and held-out reconstructions
    for setting its floor."""

    samples: torch.Tensor
    reconstructions: torch.Tensor
    held_out: torch.Tensor


@torch.no_grad()
def hallucination_bank(
    cvae: CVAE, frames: Frames, per_context: int, seed: int, device: torch.device
) -> torch.Tensor:
    """uint8 (C, per_context, 3, h, w): CVAE samples for every training context, drawn once."""
    generator = torch.Generator(device=device).manual_seed(seed)
    bank = []
    with progress.bar("hallucinate negatives", frames.n_contexts) as advance:
        for context in frames.contexts:
            images = cvae.sample(float_images(context[None], device), per_context, generator)
            bank.append(as_uint8(images))
            advance()
    return torch.stack(bank)


@torch.no_grad()
def reconstruction_bank(
    cvae: CVAE, frames: Frames, per_context: int, rng: np.random.Generator, device: torch.device
) -> torch.Tensor:
    """uint8 (C, per_context, 3, h, w): CVAE reconstructions of random real frames of every context."""
    bank = []
    for c in frames.each_context():
        j = rng.integers(frames.n_trajectories, size=per_context)
        t = rng.integers(frames.length + 1, size=per_context)
        images = float_images(frames.observations[c, j, t], device)
        contexts = float_images(frames.contexts[c].expand(per_context, -1, -1, -1), device)
        bank.append(as_uint8(cvae.reconstruct(images, contexts)))
    return torch.stack(bank)


def as_uint8(images: torch.Tensor) -> torch.Tensor:
    return (images.clamp(0, 1) * 255).round().to(torch.uint8).cpu()


def make_banks(cvae: CVAE, frames: Frames, config: CpcConfig, seed: int, device: torch.device) -> Banks:
    rng = np.random.default_rng(seed)
    return Banks(
        samples=hallucination_bank(cvae, frames, config.samples_per_context, seed, device),
        reconstructions=reconstruction_bank(cvae, frames, config.samples_per_context, rng, device),
        held_out=reconstruction_bank(cvae, frames, HELD_OUT_PER_CONTEXT, rng, device),
    )
