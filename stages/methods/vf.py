"""Visual Foresight: the cross-entropy method over action sequences scored by the video predictor's frame at
the end of the horizon; part of the best sequence is executed, then it plans again. Its "plan" is the
predicted frames of the best sequence. Two costs: pixel MSE to the goal image, and the distance between the
centres of the agent's colour (green) in prediction and goal."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from stages.control.episode import Episode, Limits, begin_episode, score_outcome
from stages.control.loop import run_each
from stages.core.config import ForesightConfig
from stages.data.images import resize
from stages.data.tasks import Task
from stages.domains.base import Domain
from stages.domains.segmentation import COLOUR_MARGIN
from stages.methods.base import MethodContext
from stages.nets.layers import to_tensor, to_uint8
from stages.nets.load import load_model
from stages.nets.video import VideoPredictor
from stages.planning.cem import CemResult, cem
from stages.planning.planner import VisualPlan
from stages.settings.presets import preset_config

NO_AGENT_DISTANCE = 2**0.5
"""Cost of a frame without any agent-coloured pixel: the largest distance within the image."""

Cost = Callable[[torch.Tensor, torch.Tensor], torch.Tensor]


def pixel_mse(frames: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Mean squared pixel difference of frames (S, 3, H, W) to the goal (1, 3, H, W), per frame."""
    return ((frames - goal) ** 2).flatten(1).mean(1)


def green_weights(frames: torch.Tensor) -> torch.Tensor:
    """(S, H, W): how far green exceeds red and blue beyond the segmentation's margin (0 elsewhere)."""
    red, green, blue = frames.unbind(-3)
    return (green - torch.maximum(red, blue) - COLOUR_MARGIN / 255.0).clamp(min=0.0)


def green_centre(frames: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(S, 2) centre of mass (row, col) of the green weights as fractions of the side, and (S,) their sum."""
    weights = green_weights(frames)
    side = frames.shape[-1]
    coords = (torch.arange(side, dtype=frames.dtype, device=frames.device) + 0.5) / side
    total = weights.sum((-2, -1))
    rows = (weights.sum(-1) * coords).sum(-1) / total.clamp(min=1e-8)
    cols = (weights.sum(-2) * coords).sum(-1) / total.clamp(min=1e-8)
    return torch.stack([rows, cols], dim=-1), total


def colour_centre_distance(frames: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """Distance between the green centres of frames (S, 3, H, W) and the goal (1, 3, H, W), per frame;
    a frame (or goal) without green costs NO_AGENT_DISTANCE."""
    centres, total = green_centre(frames)
    goal_centre, goal_total = green_centre(goal)
    distance = (centres - goal_centre).norm(dim=-1)
    missing = (total < 1e-6) | (goal_total < 1e-6)
    return torch.where(missing, torch.full_like(distance, NO_AGENT_DISTANCE), distance)


COSTS: dict[str, Cost] = {"mse": pixel_mse, "green": colour_centre_distance}


@torch.no_grad()
def plan_actions(
    model: VideoPredictor,
    obs: torch.Tensor,
    context: torch.Tensor,
    goal: torch.Tensor,
    cost: Cost,
    config: ForesightConfig,
    rng: np.random.Generator,
) -> CemResult:
    """The action sequence whose predicted final frame costs least."""

    def sequence_costs(actions: np.ndarray) -> np.ndarray:
        final = model.final_frames(obs, context, torch.from_numpy(actions).to(obs.device))
        return cost(final, goal).cpu().numpy()

    return cem(
        sequence_costs,
        config.horizon,
        model.hparams["action_dim"],
        model.action_bound,
        config.iterations,
        config.samples,
        config.elites,
        rng,
    )


@torch.no_grad()
def foresight_episode(
    domain: Domain,
    task: Task,
    model: VideoPredictor,
    cost: Cost,
    config: ForesightConfig,
    limits: Limits,
    rng: np.random.Generator,
) -> Episode:
    size = model.hparams["image_size"]
    device = next(model.parameters()).device
    episode, task_images = begin_episode(domain, task)
    context_small, goal_small = resize(task_images.context, size), resize(task_images.goal, size)
    context, goal = to_tensor(context_small[None], device), to_tensor(goal_small[None], device)

    def reached() -> bool:
        return domain.distance(episode.states[-1], task.goal) <= limits.stop_threshold

    while not episode.plans or (episode.steps < limits.max_steps and not reached()):
        obs_small = resize(episode.observations[-1], size)
        obs = to_tensor(obs_small[None], device)
        started = time.perf_counter()
        best = plan_actions(model, obs, context, goal, cost, config, rng)
        predicted = to_uint8(model(obs, context, torch.from_numpy(best.actions)[None].to(device))[0])
        episode.plan_seconds.append(time.perf_counter() - started)
        images = np.concatenate([obs_small[None], predicted])
        episode.plans.append(VisualPlan(images, [], torch.empty(0), float("nan"), best.cost))
        episode.scores.append(vars(domain.plan_scores(images, context_small, goal_small)))
        for action in best.actions[: config.act_steps]:
            if episode.steps >= limits.max_steps or reached():
                break
            episode.actions.append(action)
            episode.states.append(domain.step(action).copy())
            episode.observations.append(domain.render())
    score_outcome(episode, domain, task, limits)
    return episode


@dataclass(frozen=True)
class VisualForesight:
    name: str
    description: str
    cost: str
    config: ForesightConfig
    needs: tuple[str, ...] = ("video",)
    independent_tasks: bool = False
    """One random stream runs through the tasks in order."""

    def params(self) -> dict[str, Any]:
        return {"cost": self.cost, **vars(self.config)}

    def configured(self, preset: str) -> VisualForesight:
        return dataclasses.replace(self, config=preset_config(ForesightConfig, preset))

    def run(self, context: MethodContext, tasks: list[Task]) -> list[Episode]:
        assert context.models.video is not None, "Visual Foresight needs a video model"
        model = load_model(context.models.video, context.device)
        assert isinstance(model, VideoPredictor)
        rng = np.random.default_rng(context.settings.seed)

        def run_one(domain: Domain, task: Task) -> Episode:
            limits = Limits.of(context.settings.execute, task, domain.spec)
            return foresight_episode(domain, task, model, COSTS[self.cost], self.config, limits, rng)

        return run_each(tasks, self.name, run_one)


METHODS = [
    VisualForesight(
        "vf-mse", "Visual Foresight: CEM over a video predictor, pixel-MSE cost", "mse", ForesightConfig()
    ),
    VisualForesight(
        "vf-green",
        "Visual Foresight: CEM over a video predictor, green-centre cost",
        "green",
        ForesightConfig(),
        needs=("video", "green_agent"),
    ),
]
