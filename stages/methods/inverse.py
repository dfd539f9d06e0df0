"""The inverse model alone, driven straight at the goal image: no plan."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from artifacts.errors import HtmError
from stages.control.episode import Episode, Limits, score_outcome
from stages.core import progress
from stages.data.images import resize
from stages.data.tasks import Task, render_task
from stages.domains import make_domain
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
def drive_to_goal(domain: Domain, task: Task, inverse: InverseModel, limits: Limits) -> Episode:
    size = inverse.hparams["image_size"]
    device = next(inverse.parameters()).device
    context_full, start_full, goal_full = render_task(domain, task)
    context = to_tensor(resize(context_full, size)[None], device)
    goal = to_tensor(resize(goal_full, size)[None], device)
    labels = domain.task_labels(task.context, task.start, task.goal)
    episode = Episode([start_full], [task.start.copy()], labels=labels, action_dim=domain.spec.action_dim)
    episode.plans.append(goal_only_plan(resize(start_full, size), resize(goal_full, size)))
    for _ in range(limits.max_steps):
        if domain.distance(episode.states[-1], task.goal) <= limits.stop_threshold:
            break
        obs = to_tensor(resize(episode.observations[-1], size)[None], device)
        action = inverse(obs, goal, context)[0].cpu().numpy().astype(np.float32)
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

    def params(self) -> dict[str, Any]:
        return {}

    def configured(self, preset: str) -> InverseOnly:
        return self

    def run(self, context: MethodContext, tasks: list[Task]) -> list[Episode]:
        if context.models.inverse is None:
            raise HtmError("the inverse method needs an inverse model; train one with `htm train-inverse`")
        inverse = load_inverse(context.models.inverse, context.device)
        episodes: list[Episode] = []
        domains: dict[str, Domain] = {}
        with progress.bar("inverse", len(tasks)) as advance:
            for task in tasks:
                domain = domains.setdefault(task.domain, make_domain(task.domain))
                limits = Limits.of(context.settings.execute, task, domain.spec)
                episodes.append(drive_to_goal(domain, task, inverse, limits))
                advance(success=f"{sum(e.success for e in episodes)}/{len(episodes)}")
        for domain in domains.values():
            domain.close()
        return episodes


METHODS = [InverseOnly()]
