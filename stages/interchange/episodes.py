"""A recording as every format reads to and writes from: episodes of frames and actions, with what htm's
own exports add (the domain, the contexts, the simulator states)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from artifacts.errors import HtmError


@dataclass
class Episode:
    """One episode: n frames and the n - 1 actions between them."""

    frames: np.ndarray
    """uint8 (n, H, W, 3) RGB."""
    actions: np.ndarray
    """float32 (n - 1, action_dim): actions[t] leads from frames[t] to frames[t + 1]."""
    states: np.ndarray | None = None
    """float32 (n, state_dim) where the source records states, else None."""
    context: int = 0
    """Which environment the episode was recorded in (an index into the recording's contexts)."""


@dataclass
class Contexts:
    """One image (and, for htm's own domains, the parameters) per environment."""

    images: np.ndarray
    """uint8 (C, H, W, 3)."""
    params: np.ndarray
    """float32 (C, context_dim); (C, 0) where the source has none."""


@dataclass
class Recording:
    """Episodes read one at a time (a source may not fit in memory), with what is known before reading
    them: how many frames each holds, and what htm's own exports add."""

    lengths: list[int]
    """Frames per episode, in order."""
    read: Callable[[], Iterator[Episode]]
    """The episodes in order, each read when it is reached."""
    contexts: Contexts | None = None
    """None: one environment, whose image is given by the user or is the first frame."""
    domain: str | None = None
    """The htm domain the data came from (htm's own exports), else None."""
    metadata: dict[str, Any] = field(default_factory=dict)
    """The dataset's `domain_metadata` (htm's own exports), else empty."""
    owners: list[int] | None = None
    """Each episode's environment (htm's own exports); None: all in environment 0."""

    def episode_contexts(self) -> list[int]:
        return self.owners if self.owners is not None else [0] * len(self.lengths)


def check_lengths(lengths: list[int], source: str) -> None:
    """Refuse a recording with no episodes or an episode of fewer than two frames (no step to learn)."""
    if not lengths:
        raise HtmError(f"{source} holds no episodes; nothing was imported")
    short = [i for i, n in enumerate(lengths) if n < 2]
    if short:
        raise HtmError(
            f"{source}: episode {short[0]} has {lengths[short[0]]} frame(s); every episode needs at least 2 "
            f"frames (one step); {len(short)} episode(s) are that short. Drop them and import again"
        )


def checked_episode(episode: Episode, index: int, expected: int, source: str, shape: tuple | None) -> Episode:
    """The episode as read, refused with one line if its arrays disagree with each other or with the first
    episode's image shape and action width."""
    frames, actions = episode.frames, episode.actions
    where = f"{source}: episode {index}"
    if frames.ndim != 4 or frames.shape[-1] != 3:
        raise HtmError(f"{where}: frames have shape {frames.shape}; expected (frames, height, width, 3) RGB")
    if frames.dtype != np.uint8:
        raise HtmError(f"{where}: frames are {frames.dtype}; expected uint8 RGB pixels")
    if len(frames) != expected:
        raise HtmError(
            f"{where}: {len(frames)} frames where the index says {expected}; the file is inconsistent"
        )
    if actions.ndim != 2 or len(actions) != len(frames) - 1:
        raise HtmError(
            f"{where}: {len(frames)} frames need {len(frames) - 1} actions (one per step), "
            f"found an array of shape {actions.shape}"
        )
    if not np.all(np.isfinite(actions)):
        raise HtmError(f"{where}: actions hold NaN or infinite values")
    if shape is not None and (frames.shape[1:] != shape[0] or actions.shape[1] != shape[1]):
        raise HtmError(
            f"{where}: frames {frames.shape[1:]} and {actions.shape[1]}-D actions, where episode 0 has "
            f"{shape[0]} and {shape[1]}-D; every episode must have the same image shape and action width"
        )
    if episode.states is not None and len(episode.states) != len(frames):
        raise HtmError(f"{where}: {len(episode.states)} states for {len(frames)} frames")
    return Episode(frames, actions.astype(np.float32), episode.states, episode.context)


def checked_episodes(recording: Recording, source: str) -> Iterator[Episode]:
    """The recording's episodes, each checked against its index and against the first episode."""
    shape: tuple | None = None
    for index, (episode, n) in enumerate(zip(recording.read(), recording.lengths, strict=True)):
        checked = checked_episode(episode, index, n, source, shape)
        shape = shape or (checked.frames.shape[1:], checked.actions.shape[1])
        yield checked
