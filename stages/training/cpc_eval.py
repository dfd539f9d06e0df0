"""Held-out checks of a trained energy model: accuracy and the plausibility floor."""

from __future__ import annotations

import numpy as np
import torch

from stages.core.config import CpcConfig
from stages.data.datasets import Frames, float_images
from stages.nets.connectivity import Connectivity
from stages.training.cpc_banks import Banks
from stages.training.cpc_losses import Alter, contrastive_logits


@torch.no_grad()
def held_out_accuracy(
    model: Connectivity,
    frames: Frames,
    bank: torch.Tensor | None,
    config: CpcConfig,
    device: torch.device,
    alter: Alter | None = None,
) -> float:
    """How often the positive outscores every negative, over a fixed set of batches."""
    rng = np.random.default_rng(54321)
    hits = total = 0
    for _ in range(8):
        c = frames.choose_contexts(rng, config.contexts_per_batch)
        logits = contrastive_logits(model, frames, bank, config, rng, device, c, alter)
        hits += int((logits.argmax(-1) == torch.arange(logits.shape[1], device=device)).sum())
        total += logits.shape[0] * logits.shape[1]
    return hits / total


@torch.no_grad()
def bank_plausibility(model: Connectivity, frames: Frames, bank: torch.Tensor) -> torch.Tensor:
    """Plausibility log-odds of every image of a bank, each with its own context."""
    device = model.W.device
    n = bank.shape[1]
    scores = []
    for c in range(frames.n_contexts):
        contexts = float_images(frames.contexts[c].expand(n, -1, -1, -1), device)
        scores.append(model.plausibility(model.embed(float_images(bank[c], device), contexts)))
    return torch.cat(scores)


def set_plausibility_floor(
    model: Connectivity, frames: Frames, banks: Banks, quantile: float
) -> dict[str, float]:
    """Sets the floor to the quantile of held-out reconstructions; returns how many prior samples pass."""
    floor = torch.quantile(bank_plausibility(model, frames, banks.held_out).double(), quantile)
    model.plausibility_floor.fill_(float(floor))
    passing = (bank_plausibility(model, frames, banks.samples) >= floor).double().mean()
    return {"plausibility_floor": round(float(floor), 4), "plausible_samples": round(float(passing), 4)}
