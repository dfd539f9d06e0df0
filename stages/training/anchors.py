"""Anchors for the energy model drawn equally from the strata of a domain's frames (the arm: block held or
lying free), so that a kind of frame the data holds little of is trained on as often as the common one."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from stages.data.datasets import steps_ahead
from stages.domains.base import Strata


@dataclass(frozen=True)
class BalancedAnchors:
    """Per context, per non-empty stratum, the flat (trajectory * (length + 1) + time) indices of the
    frames that can anchor a positive at least ``min_ahead`` steps ahead."""

    members: tuple[tuple[np.ndarray, ...], ...]
    length: int

    @classmethod
    def from_states(cls, states: np.ndarray, strata: Strata, min_ahead: int) -> BalancedAnchors:
        """From dataset states (C, J, L + 1, state_dim)."""
        labels = strata(states)
        length = states.shape[2] - 1
        usable = np.arange(length + 1) <= length - min_ahead
        members = []
        for context_labels in labels:
            flat = np.where(usable[None, :], context_labels, -1).reshape(-1)
            members.append(tuple(np.flatnonzero(flat == s) for s in np.unique(flat) if s >= 0))
        return cls(tuple(members), length)

    def sample(
        self,
        rng: np.random.Generator,
        contexts: np.ndarray,
        max_ahead: int,
        min_ahead: int = 1,
        decay: float = 1.0,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(trajectory, time, k) for anchors of these contexts: a stratum of the anchor's context drawn
        uniformly, a frame of it uniformly, then min_ahead <= k <= max_ahead with time + k <= length, as
        `steps_ahead` draws it."""
        flat = np.empty(len(contexts), np.int64)
        for context in np.unique(contexts):
            where = np.flatnonzero(contexts == context)
            strata = self.members[context]
            chosen = rng.integers(len(strata), size=len(where))
            for s, group in enumerate(strata):
                picked = where[chosen == s]
                flat[picked] = group[rng.integers(len(group), size=len(picked))]
        j, t = np.divmod(flat, self.length + 1)
        top = np.minimum(max_ahead, self.length - t)
        k = min_ahead + steps_ahead(rng, top - min_ahead + 1, decay)
        return j, t, k


def balanced_anchors(dataset_path: Path, strata: Strata, min_ahead: int) -> BalancedAnchors:
    with h5py.File(dataset_path, "r") as f:
        states = f["states"][()]
    return BalancedAnchors.from_states(states, strata, min_ahead)
