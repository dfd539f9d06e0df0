"""The inverse model alone, driven straight at the goal image: no plan."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from artifacts.errors import HtmError
from stages.control.episode import Episode, Limits, begin_episode, score_outcome
from stages.control.loop import run_each
from stages.control.turning import TargetTurn
from stages.data.images import resize
from stages.data.tasks import Task
from stages.domains.base import Domain
from stages.methods.base import MethodContext
from stages.nets.inverse import InverseModel
from stages.nets.layers import to_tensor
from stages.nets.load import load_inverse
from stages.planning.planner import VisualPlan


def goal_only_plan(start: np.ndarray, goal: np.ndarray) -> VisualPlan:
    """The two images the controller sees as its 'plan': where it is and where it should be."""
    return VisualPlan(np.stack([start, goal]), [], torch.empty(0), float("nan"), float("nan"))


@torch.no_grad()
def drive_to_goal(
    domain: Domain, task: Task, inverse: InverseModel, limits: Limits, turn_to: str = "off"
) -> Episode:
    """The inverse model's action towards the goal image at every step; with `turn_to` (any value but
    `off`, the goal being its only target), the controller's turn onto the goal's orientation too."""
    turner = TargetTurn.of(domain.spec.goal_turn, turn_to)
    size = inverse.hparams["image_size"]
    device = next(inverse.parameters()).device
    episode, images = begin_episode(domain, task)
    context = to_tensor(resize(images.context, size)[None], device)
    goal = to_tensor(resize(images.goal, size)[None], device)
    episode.plans.append(goal_only_plan(resize(images.start, size), resize(images.goal, size)))
    for _ in range(limits.max_steps):
        if domain.distance(episode.states[-1], task.goal) <= limits.stop_threshold:
            break
        obs = to_tensor(resize(episode.observations[-1], size)[None], device)
        previous = None
        if inverse.history:
            before = episode.observations[max(len(episode.observations) - 2, 0)]
            previous = to_tensor(resize(before, size)[None], device)
        action = inverse(obs, goal, context, previous)[0].cpu().numpy().astype(np.float32)
        if turner is not None:
            action, turning = turner.adjust(action, "goal", (episode.observations[-1], images.goal))
            episode.turn_steps += turning
        episode.actions.append(action)
        episode.states.append(domain.step(action).copy())
        episode.observations.append(domain.render())
    score_outcome(episode, domain, task, limits)
    return episode


@dataclass(frozen=True)
class InverseOnly:
    name: str = "inverse"
    description: str = "Inverse model driven straight at the goal image, no plan"
    needs: tuple[str, ...] = ()
    independent_tasks: bool = True

    def params(self) -> dict[str, Any]:
        return {}

    def configured(self, preset: str) -> InverseOnly:
        return self

    def run(self, context: MethodContext, tasks: list[Task]) -> list[Episode]:
        if context.models.inverse is None:
            raise HtmError("the inverse method needs an inverse model; train one with `htm train-inverse`")
        inverse = load_inverse(context.models.inverse, context.device)

        def run_one(domain: Domain, task: Task) -> Episode:
            execute = context.settings.execute
            limits = Limits.of(execute, task, domain.spec)
            return drive_to_goal(domain, task, inverse, limits, execute.turn_to)

        return run_each(tasks, "inverse", run_one)


METHODS = [InverseOnly()]
