"""One way per action component, held while the controller heads for one waypoint: for an inverse model
with a binned head, where two ways are about as good (a half turn either way, round either end of an
obstacle) and the likeliest value can flip between them from one step to the next."""

from __future__ import annotations

from collections.abc import Hashable

import numpy as np
import torch


class HeldWay:
    """At each new target, draws one bin per action component from the head's probabilities and keeps its
    side of zero; every step then acts on the likeliest value on that side (zero included)."""

    def __init__(self, values: torch.Tensor, seed: int = 0) -> None:
        """`values`: the bins' action values, evenly spaced from -bound to bound."""
        self.values = values.cpu().numpy()
        self.rng = np.random.default_rng(seed)
        self.target: Hashable = None
        self.sides = np.zeros(0)

    def act(self, logits: torch.Tensor, target: Hashable) -> np.ndarray:
        """The action (action_dim,) for the head's scores (action_dim, bins) towards `target`."""
        scores = logits.float().cpu().numpy()
        if target != self.target:
            self.target = target
            self.sides = np.sign(self.values[[self.draw(row) for row in scores]])
        allowed = self.values[None, :] * self.sides[:, None] >= 0
        return self.values[np.where(allowed, scores, -np.inf).argmax(-1)].astype(np.float32)

    def draw(self, scores: np.ndarray) -> int:
        p = np.exp(scores - scores.max())
        return int(self.rng.choice(len(p), p=p / p.sum()))
