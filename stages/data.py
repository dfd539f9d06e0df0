"""A dataset artifact in memory at the networks' resolution, and batched sampling from it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np
import torch

from artifacts.h5io import read_json_attr
from artifacts.store import ArtifactInfo
from stages.images import resize
from stages.nets import to_tensor


@dataclass
class Frames:
    """Observations as uint8 (C, J, L + 1, 3, h, w) and context images as uint8 (C, 3, h, w)."""

    observations: torch.Tensor
    contexts: torch.Tensor
    actions: torch.Tensor
    metadata: dict[str, Any]

    @property
    def n_contexts(self) -> int:
        return self.observations.shape[0]

    @property
    def n_trajectories(self) -> int:
        return self.observations.shape[1]

    @property
    def length(self) -> int:
        """Actions per trajectory."""
        return self.observations.shape[2] - 1

    def sample_index(
        self, rng: np.random.Generator, n: int, max_ahead: int, min_ahead: int = 1
    ) -> tuple[np.ndarray, ...]:
        """n random (context, trajectory, time, k): min_ahead <= k <= max_ahead, time + k <= length."""
        k = rng.integers(min_ahead, min(max_ahead, self.length) + 1, size=n)
        t = (rng.random(n) * (self.length - k + 1)).astype(np.int64)
        c = rng.integers(self.n_contexts, size=n)
        j = rng.integers(self.n_trajectories, size=n)
        return c, j, t, k


def float_images(images: torch.Tensor, device: torch.device) -> torch.Tensor:
    return images.to(device, non_blocking=True).float().div_(255.0)


def load_frames(info: ArtifactInfo, image_size: int) -> Frames:
    with h5py.File(info.path, "r") as f:
        observations = resize(f["observations"][()], image_size)
        contexts = resize(f["contexts/images"][()], image_size)
        actions = torch.from_numpy(f["actions"][()])
        metadata = read_json_attr(f, "domain_metadata")
    as_uint8 = lambda a: torch.from_numpy(np.ascontiguousarray(np.moveaxis(a, -1, -3)))  # noqa: E731
    return Frames(as_uint8(observations), as_uint8(contexts), actions, metadata)


__all__ = ["Frames", "float_images", "load_frames", "to_tensor"]
