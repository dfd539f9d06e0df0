"""What every planning method offers to `htm evaluate`: a name, the models it needs, and episodes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import torch

from artifacts.store import Store
from stages.control.episode import Episode
from stages.data.tasks import Task
from stages.settings.specs import Models, PlanningSettings


@dataclass(frozen=True)
class MethodContext:
    """Everything a method may use to run tasks: the store, the trained models and the shared settings."""

    store: Store
    models: Models
    settings: PlanningSettings
    device: torch.device


class Method(Protocol):
    name: str
    description: str
    """One line for `--help` and the report's table."""
    needs: tuple[str, ...]
    """Models beyond the CVAE, CPC and inverse model that it needs (`classifier` and/or `video`), and
    `green_agent` where it follows the agent by its green pixels."""
    independent_tasks: bool
    """Each task's episode depends on that task alone, not on the tasks run before it, so the tasks may be
    split between processes with the same episodes."""

    def params(self) -> dict[str, Any]:
        """What determines its results beyond the shared settings (part of the evaluation's key)."""
        ...

    def configured(self, preset: str) -> Method:
        """The method with its own settings taken from a preset (itself when it has none)."""
        ...

    def run(self, context: MethodContext, tasks: list[Task]) -> list[Episode]:
        """One episode per task, in order, each with its plans, scores and plan times."""
        ...
