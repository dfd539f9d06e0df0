"""One htm domain as a Gymnasium environment over its held-out test tasks (see `stages.envs`)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from stages.data.tasks import Task, held_out_task, render_task
from stages.domains import Domain, domain_spec, make_domain

TASKS = 20
"""Held-out test tasks an episode is drawn from by default: the first 20, as `htm evaluate` runs."""


class HtmEnv(gym.Env[np.ndarray, np.ndarray]):
    """Pixel observations of a domain's held-out tasks; the context and goal images are in `info`."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, domain: str, tasks: int = TASKS, render_mode: str | None = "rgb_array") -> None:
        spec = domain_spec(domain)
        self.domain_name, self.tasks, self.render_mode = domain, tasks, render_mode
        self.observation_space = spaces.Box(0, 255, (spec.image_size, spec.image_size, 3), np.uint8)
        bound = np.full(spec.action_dim, spec.action_bound, np.float32)
        self.action_space = spaces.Box(-bound, bound, dtype=np.float32)
        self._domain: Domain | None = None
        self._task: Task | None = None
        self._state: np.ndarray | None = None
        self._observation: np.ndarray | None = None

    @property
    def simulator(self) -> Domain:
        if self._domain is None:
            self._domain = make_domain(self.domain_name)
        return self._domain

    def task(self, index: int) -> Task:
        """Held-out test task `index`, the one `htm task --domain D --split test --index I` writes."""
        return held_out_task(self.simulator, "test", index)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = options or {}
        index = int(options.get("task", self.np_random.integers(self.tasks)))
        self._task = self.task(index)
        context, start, goal = render_task(self.simulator, self._task)
        self._state, self._observation = self._task.start, start
        info = {"task": index, "context_image": context, "goal_image": goal, "distance": self._distance()}
        return start, info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._task is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        spec = self.simulator.spec
        clipped = np.clip(np.asarray(action, np.float32), -spec.action_bound, spec.action_bound)
        self._state = self.simulator.step(clipped)
        self._observation = self.simulator.render()
        distance = self._distance()
        reached = distance < spec.success_threshold
        return self._observation, float(reached), reached, False, {"distance": distance}

    def _distance(self) -> float:
        """The domain's distance of the current state from the task's goal."""
        assert self._task is not None and self._state is not None
        return float(self.simulator.distance(self._state, self._task.goal))

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        return None if self._observation is None else self._observation.copy()

    def close(self) -> None:
        if self._domain is not None:
            self._domain.close()
            self._domain = None
