"""Each dataset frame's kind (the domain's `anchor_strata`, read off the states), on which the inverse
model's kind head trains; every fifth trajectory is kept out of its loss to measure it."""

from __future__ import annotations

from dataclasses import dataclass

import h5py
import numpy as np
import torch
from torch import nn

from artifacts.store import ArtifactInfo
from stages.data.datasets import Frames, float_images
from stages.domains.base import Strata
from stages.nets.inverse import InverseModel

HELD_OUT_EVERY = 5
"""Trajectories j with j % HELD_OUT_EVERY == 0 are kept out of the kind head's loss."""
HELD_OUT_FRAMES = 2048


@dataclass(frozen=True)
class FrameKinds:
    kinds: np.ndarray
    """int (contexts, trajectories, steps + 1): each frame's kind."""
    weights: torch.Tensor
    """(classes,): each kind's loss weight, so that every kind weighs alike in the training frames."""

    @classmethod
    def read(cls, dataset: ArtifactInfo, strata: Strata) -> FrameKinds:
        with h5py.File(dataset.path, "r") as f:
            kinds = np.asarray(strata(f["states"][()]), np.int64)
        training = kinds[:, np.arange(kinds.shape[1]) % HELD_OUT_EVERY != 0]
        counts = np.bincount(training.reshape(-1), minlength=max(2, int(kinds.max()) + 1)).astype(np.float64)
        present = counts > 0
        weights = np.where(present, counts.sum() / (present.sum() * np.maximum(counts, 1)), 0.0)
        return cls(kinds, torch.tensor(weights, dtype=torch.float32))

    @property
    def classes(self) -> int:
        return len(self.weights)

    def of_ends(self, index: tuple[np.ndarray, ...]) -> tuple[torch.Tensor, torch.Tensor]:
        """The kinds of a batch's observations then targets, and 1 where their trajectory trains the head."""
        c, j, t, k = index
        labels = np.concatenate([self.kinds[c, j, t], self.kinds[c, j, t + k]])
        training = np.tile(j % HELD_OUT_EVERY != 0, 2)
        return torch.from_numpy(labels), torch.from_numpy(training.astype(np.float32))

    def loss(
        self, model: InverseModel, images: torch.Tensor, labels: torch.Tensor, training: torch.Tensor
    ) -> torch.Tensor:
        assert model.kind_head is not None
        logits = model.kind_head(images)
        labels, training = labels.to(logits.device), training.to(logits.device)
        each = nn.functional.cross_entropy(
            logits, labels, weight=self.weights.to(logits.device), reduction="none"
        )
        return (each * training).sum() / training.sum().clamp(min=1.0)

    @torch.no_grad()
    def held_out(self, model: InverseModel, frames: Frames, device: torch.device) -> dict[str, float]:
        """The kind head's accuracy on frames of the held-out trajectories, over all and per kind (the
        network in evaluation mode, as the controller reads it)."""
        model.eval()
        rng = np.random.default_rng(778)
        held = np.arange(frames.n_trajectories)[::HELD_OUT_EVERY]
        c = frames.sample_contexts(rng, HELD_OUT_FRAMES)
        j = held[rng.integers(len(held), size=HELD_OUT_FRAMES)]
        t = rng.integers(frames.length + 1, size=HELD_OUT_FRAMES)
        found = model.kinds(float_images(frames.observations[c, j, t], device)).cpu().numpy()
        truth = self.kinds[c, j, t]
        figures = {"kind_accuracy": round(float((found == truth).mean()), 4)}
        for kind in np.unique(truth):
            figures[f"kind_accuracy_{int(kind)}"] = round(float((found[truth == kind] == kind).mean()), 4)
        return figures
