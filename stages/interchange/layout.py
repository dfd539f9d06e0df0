"""How episodes of any length become the dataset artifact's trajectories of one length.

An episode of n frames is cut into trajectories of `length` steps that start every `length` steps, each
sharing its first frame with the previous one's last, so that every step of the episode lies in one of
them; where the steps do not divide evenly, one more trajectory ends at the episode's last frame. Episodes
recorded in one environment fill that environment's row of trajectories.
"""

from __future__ import annotations

from dataclasses import dataclass

from artifacts.errors import HtmError

MAX_DEFAULT_LENGTH = 50
"""Without --length, trajectories take the shortest episode's steps, at most this many."""


@dataclass(frozen=True)
class Piece:
    """One trajectory: frames first .. first + length of an episode."""

    episode: int
    first: int


def starts(frames: int, length: int) -> list[int]:
    """First frames of the trajectories of `length` steps that cover an episode of `frames` frames."""
    steps = frames - 1
    firsts = list(range(0, steps - length + 1, length))
    if firsts[-1] + length < steps:
        firsts.append(steps - length)
    return firsts


def default_length(lengths: list[int]) -> int:
    return min(min(lengths) - 1, MAX_DEFAULT_LENGTH)


@dataclass(frozen=True)
class Layout:
    """Which piece of which episode fills each trajectory, per environment, and which episodes are held
    back from training for the offline evaluation."""

    length: int
    rows: list[list[Piece]]
    """Per context, its trajectories in order."""
    held_out: list[int]

    @property
    def grid(self) -> tuple[int, int, int]:
        """(contexts, trajectories per context, frames per trajectory)."""
        return len(self.rows), len(self.rows[0]), self.length + 1


def plan_layout(lengths: list[int], contexts: list[int], length: int, held_out: int) -> Layout:
    """The trajectories of the episodes (the last `held_out` kept apart); every context must end up with the
    same number of trajectories, as the artifact stores them as one array."""
    if length < 1:
        raise HtmError(f"--length must be at least 1 step, got {length}")
    if not 0 <= held_out < len(lengths):
        raise HtmError(
            f"--held-out {held_out} must leave at least one of the {len(lengths)} episodes for training"
        )
    training = range(len(lengths) - held_out)
    too_short = [e for e in training if lengths[e] - 1 < length]
    if too_short:
        raise HtmError(
            f"episode {too_short[0]} has {lengths[too_short[0]] - 1} steps, fewer than --length {length}; "
            f"pass --length {min(lengths[e] for e in training) - 1} or less"
        )
    n_contexts = max(contexts[e] for e in training) + 1
    rows: list[list[Piece]] = [[] for _ in range(n_contexts)]
    for e in training:
        rows[contexts[e]].extend(Piece(e, first) for first in starts(lengths[e], length))
    counts = sorted({len(row) for row in rows})
    if len(counts) > 1:
        raise HtmError(
            f"the environments hold different numbers of trajectories ({counts[0]} to {counts[-1]}) of "
            f"{length} steps; a dataset stores the same number for each. Record as many steps in each "
            "environment, or import one environment at a time"
        )
    return Layout(length, rows, list(range(len(lengths) - held_out, len(lengths))))
