"""A dataset artifact in memory at the networks' resolution, and batched sampling from it.

The frames are read context by context into one preallocated array. A dataset larger than its memory
budget keeps only a window of contexts in memory (see `stages.window`); sampling then draws from the
contexts in memory, and the training loop moves the window on as it goes.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import torch

from artifacts.h5io import read_json_attr
from artifacts.store import ArtifactInfo
from stages.core.window import Window
from stages.data.images import resize
from stages.nets.layers import to_tensor


def _channels_first(images: np.ndarray) -> torch.Tensor:
    """uint8 (..., H, W, 3) as a contiguous uint8 tensor (..., 3, H, W)."""
    return torch.from_numpy(np.ascontiguousarray(np.moveaxis(images, -1, -3)))


def _frames_shape(observations: h5py.Dataset, image_size: int) -> tuple[int, ...]:
    """(C, J, L + 1, 3, h, w): the shape of a dataset's observations in memory."""
    return (*observations.shape[:3], 3, image_size, image_size)


def _read_contexts(
    observations: h5py.Dataset,
    contexts: Iterable[int],
    slots: Iterable[int],
    image_size: int,
    out: torch.Tensor,
) -> None:
    """Reads the frames of each context (resized) into its slot of `out`, one context at a time."""
    for context, slot in zip(contexts, slots, strict=True):
        out[slot] = _channels_first(resize(observations[context], image_size))


class ContextWindow:
    """The frames of a dataset file, indexed like uint8 (C, J, L + 1, 3, h, w) by context, trajectory and
    time, of which only some contexts are in memory; indexing any other context is an error."""

    def __init__(self, path: Path, image_size: int, window: Window, shape: tuple[int, ...]) -> None:
        self.path, self.image_size, self.window, self.shape = path, image_size, window, shape
        self._frames = torch.empty((window.contexts, *shape[1:]), dtype=torch.uint8)
        self._slot = np.full(shape[0], -1)
        self.resident = np.empty(0, np.int64)
        """The contexts in memory, in the window's order."""
        self.at_update(0)

    def at_update(self, update: int) -> None:
        self.make_resident(self.window.resident_at(update, self.shape[0]))

    def make_resident(self, contexts: np.ndarray) -> None:
        """Brings these contexts (at most the window's size) into memory, reading only those not in it."""
        staying = np.intersect1d(self.resident, contexts)
        self._slot[np.setdiff1d(self.resident, contexts)] = -1
        entering = contexts[self._slot[contexts] < 0]
        free = np.setdiff1d(np.arange(self.window.contexts), self._slot[staying])[: len(entering)]
        with h5py.File(self.path, "r") as f:
            _read_contexts(f["observations"], entering, free, self.image_size, self._frames)
        self._slot[entering] = free
        self.resident = np.asarray(contexts, np.int64)

    def __getitem__(self, index: Any) -> torch.Tensor:
        contexts, *rest = index if isinstance(index, tuple) else (index,)
        slots = self._slot[contexts]
        if np.any(slots < 0):
            raise IndexError("indexed the frames of a context that is not in memory")
        return self._frames[(slots, *rest)]


@dataclass
class Frames:
    """Observations as uint8 (C, J, L + 1, 3, h, w), all in memory or a window of contexts, and context
    images as uint8 (C, 3, h, w)."""

    observations: torch.Tensor | ContextWindow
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

    @property
    def resident(self) -> np.ndarray:
        """The contexts whose frames are in memory: all of them, unless only a window of them is."""
        if isinstance(self.observations, ContextWindow):
            return self.observations.resident
        return np.arange(self.n_contexts)

    def sample_contexts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n random contexts in memory, with repeats."""
        resident = self.resident
        return resident[rng.integers(len(resident), size=n)]

    def choose_contexts(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n random contexts in memory, distinct unless fewer than n are."""
        resident = self.resident
        return resident[rng.choice(len(resident), n, replace=len(resident) < n)]

    def sample_index(
        self, rng: np.random.Generator, n: int, max_ahead: int, min_ahead: int = 1, decay: float = 1.0
    ) -> tuple[np.ndarray, ...]:
        """n random (context, trajectory, time, k): min_ahead <= k <= max_ahead, time + k <= length, k
        drawn as `steps_ahead` draws it."""
        top = min(max_ahead, self.length)
        if decay == 1.0:
            k = rng.integers(min_ahead, top + 1, size=n)
        else:
            k = min_ahead + steps_ahead(rng, np.full(n, top - min_ahead + 1), decay)
        t = (rng.random(n) * (self.length - k + 1)).astype(np.int64)
        c = self.sample_contexts(rng, n)
        j = rng.integers(self.n_trajectories, size=n)
        return c, j, t, k

    def at_update(self, update: int) -> None:
        """Brings the window of contexts of this training update into memory (nothing to do when all are)."""
        if isinstance(self.observations, ContextWindow):
            self.observations.at_update(update)

    def each_context(self) -> Iterator[int]:
        """Every context in order, its frames in memory while it is visited; afterwards the same contexts
        are in memory as before."""
        window = self.observations
        if not isinstance(window, ContextWindow):
            yield from range(self.n_contexts)
            return
        before = window.resident
        for start in range(0, self.n_contexts, window.window.contexts):
            block = np.arange(start, min(start + window.window.contexts, self.n_contexts))
            window.make_resident(block)
            yield from block.tolist()
        window.make_resident(before)


def steps_ahead(rng: np.random.Generator, choices: np.ndarray, decay: float) -> np.ndarray:
    """For each entry m of `choices`, an i in 0..m-1 with probability proportional to decay ** i (a
    geometric law cut at m, drawn by inverting its distribution function); decay 1 is uniform."""
    u = rng.random(len(choices))
    if decay == 1.0:
        return (u * choices).astype(np.int64)
    i = np.floor(np.log1p(-u * (1.0 - decay ** choices.astype(np.float64))) / np.log(decay))
    return np.clip(i, 0, choices - 1).astype(np.int64)


def float_images(images: torch.Tensor, device: torch.device) -> torch.Tensor:
    return images.to(device, non_blocking=True).float().div_(255.0)


def load_frames(info: ArtifactInfo, image_size: int, window: Window | None = None) -> Frames:
    """The dataset at `image_size` px: every context's frames, or with a window only the window's (read
    from the file as it moves)."""
    observations: torch.Tensor | ContextWindow
    with h5py.File(info.path, "r") as f:
        shape = _frames_shape(f["observations"], image_size)
        if window is None:
            observations = torch.empty(shape, dtype=torch.uint8)
            every = range(shape[0])
            _read_contexts(f["observations"], every, every, image_size, observations)
        contexts = _channels_first(resize(f["contexts/images"][()], image_size))
        actions = torch.from_numpy(f["actions"][()])
        metadata = read_json_attr(f, "domain_metadata")
    if window is not None:
        observations = ContextWindow(info.path, image_size, window, shape)
    return Frames(observations, contexts, actions, metadata)


__all__ = ["ContextWindow", "Frames", "float_images", "load_frames", "to_tensor"]
