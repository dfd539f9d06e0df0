"""Positives that never lie past a change of the anchor's kind of frame (the arm: block lying free, block
held), so that an edge from a frame of one kind ends at the first frame of the next: from a free block, at
its grasp, which is how the domain's check judges one edge."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from stages.data.datasets import steps_ahead
from stages.domains.base import Strata

NEVER = np.iinfo(np.int64).max
"""The horizon of a frame whose stratum does not change for the rest of its trajectory."""


@dataclass(frozen=True)
class StratumHorizon:
    """Per frame (C, J, L + 1): how many steps ahead the first frame of another stratum lies in its
    trajectory (that frame included), NEVER when the stratum does not change before the trajectory ends."""

    steps: np.ndarray

    @classmethod
    def from_states(cls, states: np.ndarray, strata: Strata) -> StratumHorizon:
        """From dataset states (C, J, L + 1, state_dim)."""
        labels = strata(states)
        steps = np.full(labels.shape, NEVER, np.int64)
        for t in range(labels.shape[-1] - 2, -1, -1):
            changes = labels[..., t + 1] != labels[..., t]
            after = steps[..., t + 1]
            steps[..., t] = np.where(changes, 1, np.where(after == NEVER, NEVER, after + 1))
        return cls(steps)

    def limit(
        self,
        rng: np.random.Generator,
        where: tuple[np.ndarray, np.ndarray, np.ndarray],
        k: np.ndarray,
        ahead: tuple[int, int],
        decay: float,
    ) -> np.ndarray:
        """The steps ahead ``k`` of anchors at (contexts, trajectories, times) ``where``, drawn from
        ``ahead`` = (min_ahead, max_ahead); those of anchors whose horizon lies below max_ahead drawn again
        from min_ahead..horizon, as `steps_ahead` draws them (never below min_ahead)."""
        min_ahead, max_ahead = ahead
        horizon = self.steps[where]
        short = horizon < max_ahead
        if not short.any():
            return k
        top = np.maximum(horizon[short], min_ahead)
        limited = k.copy()
        limited[short] = min_ahead + steps_ahead(rng, top - min_ahead + 1, decay)
        return limited


def stratum_horizon(dataset_path: Path, strata: Strata) -> StratumHorizon:
    with h5py.File(dataset_path, "r") as f:
        states = f["states"][()]
    return StratumHorizon.from_states(states, strata)
