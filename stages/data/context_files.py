"""One context's collected trajectories, and the file each is saved to in a collection's work folder while
the collection runs (by any executor), so that a collection resumes from the contexts already saved."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stages.core.config import CollectConfig
from stages.core.seeds import context_rng
from stages.domains.base import Domain


@dataclass
class ContextData:
    context: np.ndarray
    context_image: np.ndarray
    observations: np.ndarray
    """uint8 (trajectories, length + 1, H, W, 3)"""
    states: np.ndarray
    actions: np.ndarray


@dataclass(frozen=True)
class TrajectoryDraws:
    """What a context's trajectories are made of, drawn from its random stream: the context, each
    trajectory's start state and actions. Rolling them out needs no randomness, so any process can."""

    context: np.ndarray
    starts: np.ndarray
    actions: np.ndarray


def draw_trajectories(domain: Domain, config: CollectConfig, rng: np.random.Generator) -> TrajectoryDraws:
    """The context and every trajectory's start and actions, in the order the stream gives them (a
    domain's actions may depend on the state it starts from, so each start is set in the simulator)."""
    context = domain.sample_context(rng)
    spec, n, length = domain.spec, config.n_trajectories, config.trajectory_length
    starts = np.empty((n, spec.state_dim), np.float32)
    actions = np.empty((n, length, spec.action_dim), np.float32)
    for j in range(n):
        starts[j] = domain.sample_state(context, rng)
        domain.reset(context, starts[j])
        actions[j] = domain.sample_actions(rng, length)
    return TrajectoryDraws(context, starts, actions)


def roll_out(
    domain: Domain, context: np.ndarray, starts: np.ndarray, actions: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """uint8 observations (n, length + 1, H, W, 3) and states (n, length + 1, state_dim) of trajectories
    from those starts under those actions."""
    n, length = actions.shape[:2]
    size, state_dim = domain.spec.image_size, domain.spec.state_dim
    observations = np.empty((n, length + 1, size, size, 3), np.uint8)
    states = np.empty((n, length + 1, state_dim), np.float32)
    for j in range(n):
        domain.reset(context, starts[j])
        states[j, 0], observations[j, 0] = starts[j], domain.render()
        for t in range(length):
            states[j, t + 1] = domain.step(actions[j, t])
            observations[j, t + 1] = domain.render()
    return observations, states


def context_data(
    domain: Domain, draws: TrajectoryDraws, observations: np.ndarray, states: np.ndarray
) -> ContextData:
    domain.reset(draws.context, draws.starts[0])
    return ContextData(draws.context, domain.render_context(), observations, states, draws.actions)


def collect_context(domain: Domain, config: CollectConfig, rng: np.random.Generator) -> ContextData:
    draws = draw_trajectories(domain, config, rng)
    observations, states = roll_out(domain, draws.context, draws.starts, draws.actions)
    return context_data(domain, draws, observations, states)


def context_file(work_dir: Path, index: int) -> Path:
    return work_dir / f"context-{index:05d}.npz"


def save_context(path: Path, data: ContextData) -> None:
    # The writer's pid in the name: a worker orphaned by a killed collect may still be saving this context.
    tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
    try:
        np.savez(tmp, **vars(data))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def load_member(files: list[Path], name: str, index: int) -> np.ndarray:
    """One array of a saved context (its others stay on disk)."""
    with np.load(files[index]) as f:
        return f[name]


def save_collected(domain: Domain, index: int, config: CollectConfig, seed: int, work_dir: Path) -> int:
    data = collect_context(domain, config, context_rng(seed, index))
    save_context(context_file(work_dir, index), data)
    return index
