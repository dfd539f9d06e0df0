"""How well an energy model sees one thing in a frame: the rank of a true successor among copies of it that
differ from it in that thing only (arm: where the block lies, where the hand is)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from stages.core.config import CpcConfig
from stages.data.datasets import Frames, float_images
from stages.nets.connectivity import Connectivity
from stages.training.cpc_losses import Alter, altered

ANCHORS = 256
"""Anchor frames per figure."""
COPIES = 8
"""Changed copies of each anchor's true successor: a model blind to the change ranks the successor first
among the 1 + COPIES candidates one time in 1 + COPIES."""
SEED = 97531
"""The anchors are a fixed draw, the same for every model trained on a dataset."""
CHUNK = 512


@torch.no_grad()
def _embedded(model: Connectivity, images: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
    device = model.W.device
    parts = []
    for i in range(0, len(images), CHUNK):
        chunk = slice(i, i + CHUNK)
        parts.append(model.embed(float_images(images[chunk], device), float_images(contexts[chunk], device)))
    return torch.cat(parts).float()


@torch.no_grad()
def successor_ranks(
    model: Connectivity, frames: Frames, config: CpcConfig, copy: Alter, rng: np.random.Generator
) -> np.ndarray:
    """Per anchor, the rank (1: best) of its true successor, k = min_k..max_k steps ahead, among itself and
    `COPIES` copies of it made by `copy`, by log f(anchor -> candidate). Anchors whose copies all equal the
    successor (nothing to change in it) are left out."""
    c, j, t, k = frames.sample_index(rng, ANCHORS, config.max_k, config.min_k)
    positives = frames.observations[c, j, t + k]
    repeated = positives.repeat_interleave(COPIES, dim=0)
    copies = altered(copy, repeated, rng)
    changed = (copies != repeated).flatten(1).any(1).view(ANCHORS, COPIES)
    context_images = frames.contexts[c]
    z_anchor = _embedded(model, frames.observations[c, j, t], context_images) @ model.W.T.float()
    z_positive = _embedded(model, positives, context_images)
    z_copies = _embedded(model, copies, context_images.repeat_interleave(COPIES, dim=0))
    positive_score = (z_anchor * z_positive).sum(-1)
    copy_scores = torch.einsum("nz,ncz->nc", z_anchor, z_copies.view(ANCHORS, COPIES, -1))
    beaten = (copy_scores >= positive_score[:, None]).cpu() & changed
    keep = changed.any(1)
    return (1 + beaten.sum(1))[keep].numpy()


def sensitivity(
    model: Connectivity, frames: Frames, config: CpcConfig, copies: Mapping[str, Alter]
) -> dict[str, float]:
    """Per kind of copy `name`: `sensitivity_<name>`, the share of anchors whose true successor outscores
    every changed copy, and `sensitivity_<name>_rank`, its mean rank (1 is best; a blind model's share is
    about 1 / (1 + COPIES))."""
    figures: dict[str, float] = {}
    for name, copy in copies.items():
        ranks = successor_ranks(model, frames, config, copy, np.random.default_rng(SEED))
        if len(ranks):
            figures[f"sensitivity_{name}"] = round(float(np.mean(ranks == 1)), 4)
            figures[f"sensitivity_{name}_rank"] = round(float(np.mean(ranks)), 3)
    return figures
