"""The cross-entropy method over action sequences, as Visual Foresight plans."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

MIN_STD_FRACTION = 0.05
"""The sampling spread never falls below this fraction of the action bound."""


@dataclass(frozen=True)
class CemResult:
    actions: np.ndarray
    """float32 (horizon, action_dim): the lowest-cost sequence drawn."""
    cost: float


def cem(
    cost: Callable[[np.ndarray], np.ndarray],
    horizon: int,
    action_dim: int,
    bound: float,
    iterations: int,
    samples: int,
    elites: int,
    rng: np.random.Generator,
) -> CemResult:
    """Minimise cost(sequences (S, horizon, action_dim)) -> (S,) over sequences in [-bound, bound]: draw from
    a Gaussian (mean 0, spread `bound` at first), refit it to the `elites` cheapest, repeat."""
    mean = np.zeros((horizon, action_dim))
    std = np.full((horizon, action_dim), float(bound))
    best = CemResult(np.zeros((horizon, action_dim), np.float32), float("inf"))
    for _ in range(iterations):
        drawn = np.clip(mean + std * rng.standard_normal((samples, horizon, action_dim)), -bound, bound)
        costs = np.asarray(cost(drawn.astype(np.float32)), np.float64)
        order = np.argsort(costs)
        if costs[order[0]] < best.cost:
            best = CemResult(drawn[order[0]].astype(np.float32), float(costs[order[0]]))
        elite = drawn[order[:elites]]
        mean, std = elite.mean(axis=0), np.maximum(elite.std(axis=0), MIN_STD_FRACTION * bound)
    return best
