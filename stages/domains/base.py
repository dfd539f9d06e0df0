"""What every simulated domain offers to the pipeline."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Domain(Protocol):
    """A family of environments (contexts) in which an agent moves, simulated and rendered with MuJoCo.

    Contexts and states are flat float32 vectors so that datasets can store them as arrays; the
    ``*_to_json`` / ``*_from_json`` pairs translate them to and from the task-file format.
    """

    name: str
    action_dim: int
    action_bound: float
    """Actions are clipped to [-action_bound, action_bound] per axis."""
    context_dim: int
    state_dim: int
    image_size: int
    success_threshold: float
    """Default distance under which a state counts as having reached the goal."""
    max_steps: int
    replan_every: int
    metres_per_pixel: float
    """Size of one pixel of a full-size observation."""

    def sample_context(self, rng: np.random.Generator) -> np.ndarray: ...

    def sample_state(self, context: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...

    def sample_action(self, rng: np.random.Generator) -> np.ndarray: ...

    def sample_task(
        self, rng: np.random.Generator, blocked: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...

    def validate_state(self, context: np.ndarray, state: np.ndarray) -> str | None:
        """Why `state` is impossible in `context`, or None when it is valid."""
        ...

    def is_blocked(self, context: np.ndarray, start: np.ndarray, goal: np.ndarray) -> bool:
        """Whether the obstacle stands in the straight line from start to goal."""
        ...

    def reset(self, context: np.ndarray, state: np.ndarray) -> None: ...

    def step(self, action: np.ndarray) -> np.ndarray: ...

    def render(self) -> np.ndarray: ...

    def render_context(self) -> np.ndarray: ...

    def distance(self, state: np.ndarray, goal: np.ndarray) -> float: ...

    def context_to_json(self, context: np.ndarray) -> dict[str, Any]: ...

    def context_from_json(self, data: dict[str, Any]) -> np.ndarray: ...

    def state_to_json(self, state: np.ndarray) -> dict[str, Any]: ...

    def state_from_json(self, data: dict[str, Any]) -> np.ndarray: ...

    def close(self) -> None: ...
