"""Disjoint random streams: training contexts and held-out tasks never share a seed sequence."""

from __future__ import annotations

import numpy as np

TRAIN_STREAM = 0
TEST_STREAM = 1
TASK_STREAM = 2
STRESS_STREAM = 3
TASK_ENTROPY = 20_200_712


def context_rng(seed: int, context_index: int) -> np.random.Generator:
    """The generator of training context `context_index` of a collection with `seed`."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(TRAIN_STREAM, context_index)))


def test_task_rng(index: int) -> np.random.Generator:
    """The generator of held-out test task `index` (independent of every training seed)."""
    return np.random.default_rng(np.random.SeedSequence(TASK_ENTROPY, spawn_key=(TEST_STREAM, index)))


def train_task_rng(seed: int, index: int) -> np.random.Generator:
    """Start and goal for a task in training context `index`."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(TASK_STREAM, index)))


def stress_task_rng(index: int) -> np.random.Generator:
    """The generator of stress task `index` (independent of training and of the test split)."""
    return np.random.default_rng(np.random.SeedSequence(TASK_ENTROPY, spawn_key=(STRESS_STREAM, index)))
