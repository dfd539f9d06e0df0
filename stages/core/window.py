"""Which contexts' frames are in memory while a network trains on a dataset larger than its memory budget."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import h5py
import numpy as np

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core.config import MemoryConfig


@dataclass(frozen=True)
class Window:
    """`contexts` consecutive contexts (taken in a circle) are in memory at a time; every `rotate_every`
    updates the window moves on by a quarter of its size, so that it visits every context in turn."""

    contexts: int
    rotate_every: int

    @property
    def stride(self) -> int:
        return max(1, self.contexts // 4)

    def resident_at(self, update: int, n_contexts: int) -> np.ndarray:
        """The contexts in memory during training update `update` (counted from 0)."""
        first = (update // self.rotate_every) * self.stride % n_contexts
        return (first + np.arange(min(self.contexts, n_contexts))) % n_contexts

    def as_params(self) -> dict[str, Any]:
        """Cache-key parameters: the window changes which frames each update sees, so it changes results."""
        return {"window": {"contexts": self.contexts, "rotate_every": self.rotate_every}}


def plan_window(dataset: ArtifactInfo, image_size: int, memory: MemoryConfig) -> Window | None:
    """The window for a dataset's frames at `image_size` px under the memory budget; None when they all fit
    (or there is no budget), and training then reads them all as it does without a budget."""
    if memory.memory_budget <= 0:
        return None
    with h5py.File(dataset.path, "r") as f:
        n_contexts, n_trajectories, frames = f["observations"].shape[:3]
    context_bytes = n_trajectories * frames * 3 * image_size**2
    fitting = int(memory.memory_budget * 2**30 // context_bytes)
    if fitting >= n_contexts:
        return None
    if fitting < 1:
        raise HtmError(
            f"one context's frames take {context_bytes / 2**20:.1f} MiB at {image_size} px, more than the "
            f"memory budget of {memory.memory_budget:g} GiB; raise --memory-budget"
        )
    return Window(fitting, memory.rotate_every)
