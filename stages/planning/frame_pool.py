"""Graph nodes where a task is, for a domain planned over dataset frames: out of every frame of the dataset,
the ones the energy model links most strongly from one image or to another."""

from __future__ import annotations

import h5py
import numpy as np
import torch

from artifacts.store import ArtifactInfo
from stages.data.images import resize
from stages.planning.planner import Planner

EMBED_CHUNK = 2048
"""Frames embedded at once."""


class FramePool:
    """Every frame of a dataset at the planner's image size, embedded once per energy model."""

    def __init__(self, frames: np.ndarray, count: int) -> None:
        self.frames, self.count = frames, count
        self._embedded: tuple[object, torch.Tensor] | None = None

    @classmethod
    def of(cls, dataset: ArtifactInfo, image_size: int, count: int) -> FramePool:
        """The dataset's frames (every context, trajectory and step) at ``image_size`` px."""
        with h5py.File(dataset.path, "r") as f:
            observations = f["observations"]
            frames = [
                resize(observations[c, j], image_size)
                for c in range(observations.shape[0])
                for j in range(observations.shape[1])
            ]
        return cls(np.concatenate(frames), count)

    def embeddings(self, planner: Planner) -> torch.Tensor:
        if self._embedded is None or self._embedded[0] is not planner.model:
            chunks = [
                planner.embed(self.frames[i : i + EMBED_CHUNK])
                for i in range(0, len(self.frames), EMBED_CHUNK)
            ]
            self._embedded = (planner.model, torch.cat(chunks))
        return self._embedded[1]

    @torch.no_grad()
    def nodes_for(
        self, first: np.ndarray, second: np.ndarray, planner: Planner, count: int = 0
    ) -> np.ndarray:
        """uint8 (at most count, H, W, 3): the frames linked most strongly from `first` (half of them) and
        to `second` (the other half; ``count`` 0: the pool's own)."""
        from_first, to_second = planner.links(self.embeddings(planner), first, second)
        wanted = count or self.count
        from_best = torch.argsort(from_first, descending=True)[: wanted - wanted // 2]
        to_best = torch.argsort(to_second, descending=True)[: wanted // 2]
        chosen = np.unique(torch.cat([from_best, to_best]).cpu().numpy())
        return self.frames[chosen]
