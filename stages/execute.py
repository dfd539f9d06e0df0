"""`htm execute`: follow a visual plan in the simulator with the inverse model, replanning as it goes."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import h5py
import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_images, write_json_attr
from artifacts.store import ArtifactInfo, Store
from stages import progress
from stages.config import ExecuteConfig
from stages.domains import domain_spec, make_domain
from stages.domains.base import SCORE_NAMES, Domain, DomainSpec, TaskLabels
from stages.images import display_size, resize, save_png, save_video, strip
from stages.models import load_inverse
from stages.nets import InverseModel, to_tensor
from stages.plan import Planner, VisualPlan, graph_for_task, make_planner
from stages.runner import StageOutcome, Work, Writer, run_stage
from stages.specs import Models, PlanningSettings, execute_spec
from stages.tasks import Task, render_task, tasks_digest


@dataclass(frozen=True)
class Limits:
    max_steps: int
    replan_every: int
    threshold: float
    """An episode succeeds when it comes this close to the goal at any step."""
    tight_threshold: float | None
    """The domain's tight success distance, if it has one: episodes run on until it (or the step limit)."""
    stall_steps: int

    @classmethod
    def of(cls, config: ExecuteConfig, task: Task, spec: DomainSpec) -> Limits:
        return cls(
            max_steps=config.max_steps or task.max_steps or spec.max_steps,
            replan_every=config.replan_every or task.replan_every or spec.replan_every,
            threshold=config.threshold or task.threshold or spec.success_threshold,
            tight_threshold=spec.tight_threshold,
            stall_steps=config.stall_steps,
        )

    @property
    def stop_threshold(self) -> float:
        """The distance at which an episode ends early."""
        return self.threshold if self.tight_threshold is None else min(self.threshold, self.tight_threshold)


@dataclass
class Episode:
    observations: list[np.ndarray]
    states: list[np.ndarray]
    actions: list[np.ndarray] = field(default_factory=list)
    plans: list[VisualPlan] = field(default_factory=list)
    scores: list[dict[str, float]] = field(default_factory=list)
    success: bool = False
    success_tight: bool | None = None
    """Whether it came within the domain's tight threshold (None for a domain without one)."""
    final_distance: float = float("inf")
    closest_distance: float = float("inf")
    labels: TaskLabels = field(default_factory=dict)
    action_dim: int = 2
    avoided: list[int] = field(default_factory=list)
    """Graph nodes left out of later plans because the controller stalled on them (or on a look-alike),
    in order."""
    plan_seconds: list[float] = field(default_factory=list)
    """Wall time of each plan (graph search, or the search over action sequences)."""
    prepare_seconds: float = 0.0
    """Wall time spent once per task before the first plan (hallucinating and building the graph)."""
    graph_images: np.ndarray | None = None
    """The graph's node images the plans were drawn from, for pictures of the plan; None without a graph."""
    densified_at: int | None = None
    """The step at which repeated stalls switched the episode to a denser graph (None: never)."""

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def no_actions(self) -> np.ndarray:
        return np.zeros((0, self.action_dim), np.float32)

    def mean_score(self, name: str) -> float:
        return float(np.mean([s[name] for s in self.scores])) if self.scores else float("nan")

    def summary(self) -> dict[str, float | bool | int | str]:
        tight = {} if self.success_tight is None else {"success_tight": self.success_tight}
        closest = {} if self.success_tight is None else {"closest_distance": round(self.closest_distance, 4)}
        return {
            "success": self.success,
            **tight,
            "final_distance": round(self.final_distance, 4),
            **closest,
            "steps": self.steps,
            "replans": len(self.plans) - 1,
            "avoided": len(self.avoided),
            "densified": self.densified_at is not None,
            **self.labels,
            **{name: round(self.mean_score(name), 4) for name in SCORE_NAMES},
        }


class Follower:
    """Chooses the waypoint and the action. A waypoint counts as reached when the energy model links the
    observation to it as strongly as the plan's own edges; the target is then the one after the furthest
    reached among the current and the next `lookahead` (never moving backwards along a plan), and the
    action is the inverse model's towards it."""

    def __init__(
        self,
        planner: Planner,
        inverse: InverseModel,
        context: np.ndarray,
        device: torch.device,
        lookahead: int = 0,
        margin: float = 0.0,
    ):
        self.planner, self.inverse, self.device = planner, inverse, device
        self.lookahead, self.margin = lookahead, margin
        self.size = int(inverse.hparams["image_size"])
        self.context = to_tensor(resize(context, self.size)[None], device)
        self.target = 1

    def reach_threshold(self, plan: VisualPlan) -> float:
        """log p above which the observation counts as linked to a plan image (the plan's edge threshold)."""
        base = plan.threshold if np.isfinite(plan.threshold) else float(np.log(1.0 / self.planner.size))
        return base + self.margin

    def advance(self, obs: np.ndarray, plan: VisualPlan) -> int:
        z = self.planner.embed(obs[None])[0]
        log_p = self.planner.log_p_to_plan(z, plan)
        window = log_p[self.target : self.target + self.lookahead + 1]
        linked = np.nonzero(window >= self.reach_threshold(plan))[0]
        if linked.size:
            self.target = min(len(plan.nodes) - 1, self.target + int(linked.max()) + 1)
        return self.target

    @torch.no_grad()
    def act(self, obs: np.ndarray, plan: VisualPlan) -> np.ndarray:
        target = plan.images[self.advance(obs, plan)]
        batch = to_tensor(resize(np.stack([obs, target]), self.size), self.device)
        return self.inverse(batch[:1], batch[1:], self.context)[0].cpu().numpy()


def stalled_region(planner: Planner, plan: VisualPlan, follower: Follower, alike: bool) -> list[int]:
    """The graph nodes to leave out after a stall on the target waypoint: that waypoint or, when the target
    is the goal, the waypoint the failed edge into the goal leaves from; with `alike`, their look-alikes."""
    stuck_on = plan.nodes[follower.target]
    if stuck_on >= planner.size:
        stuck_on = plan.nodes[follower.target - 1]
    if stuck_on >= planner.size:
        return []
    return planner.alike(stuck_on, follower.reach_threshold(plan)) if alike else [stuck_on]


Densify = Callable[[], Planner]
"""Builds the planner over a denser graph of the same context."""


def run_episode(
    domain: Domain,
    task: Task,
    planner: Planner,
    inverse: InverseModel,
    config: ExecuteConfig,
    device: torch.device,
    densify: Densify | None = None,
) -> Episode:
    limits = Limits.of(config, task, domain.spec)
    size = planner.graph.images.shape[1]
    context_full, start_full, goal_full = render_task(domain, task)
    context, goal = resize(context_full, size), resize(goal_full, size)
    follower = Follower(planner, inverse, context, device, config.lookahead, config.reach_margin)
    labels = domain.task_labels(task.context, task.start, task.goal)
    episode = Episode([start_full], [task.start.copy()], labels=labels, action_dim=domain.spec.action_dim)

    def replan(obs: np.ndarray) -> VisualPlan:
        started = time.perf_counter()
        plan = planner.plan(obs, goal, avoid=episode.avoided)
        episode.plan_seconds.append(time.perf_counter() - started)
        episode.plans.append(plan)
        episode.scores.append(vars(domain.plan_scores(plan.images, context, goal)))
        follower.target = 1
        return plan

    obs = resize(start_full, size)
    plan = replan(obs)
    stalled, stalls, last_target = 0, 0, follower.target
    for step in range(limits.max_steps):
        if domain.distance(episode.states[-1], task.goal) <= limits.stop_threshold:
            break
        is_stalled = stalled >= limits.stall_steps
        stalls += is_stalled
        if step and (step % limits.replan_every == 0 or is_stalled):
            if densify is not None and is_stalled and stalls == config.densify_after:
                planner = follower.planner = switch_to_denser(episode, densify, step)
            elif config.avoid_stalled and is_stalled:
                region = stalled_region(planner, plan, follower, config.avoid_alike)
                episode.avoided.extend(n for n in region if n not in set(episode.avoided))
            plan, stalled = replan(obs), 0
            last_target = follower.target
        action = follower.act(obs, plan)
        stalled = 0 if follower.target > last_target else stalled + 1
        last_target = follower.target
        episode.actions.append(action.astype(np.float32))
        episode.states.append(domain.step(action).copy())
        episode.observations.append(domain.render())
        obs = resize(episode.observations[-1], size)
    score_outcome(episode, domain, task, limits)
    return episode


def switch_to_denser(episode: Episode, densify: Densify, step: int) -> Planner:
    """The denser graph's planner; nodes avoided so far are of the old graph, so none is avoided now."""
    episode.densified_at = step
    episode.avoided.clear()
    return densify()


def score_outcome(episode: Episode, domain: Domain, task: Task, limits: Limits) -> None:
    """Final and closest distance of a finished episode, and its success at each threshold."""
    distances = [domain.distance(state, task.goal) for state in episode.states]
    episode.final_distance, episode.closest_distance = distances[-1], min(distances)
    episode.success = episode.closest_distance <= limits.threshold
    if limits.tight_threshold is not None:
        episode.success_tight = episode.closest_distance <= limits.tight_threshold


def run_tasks(
    store: Store, tasks: list[Task], models: Models, settings: PlanningSettings, device: torch.device
) -> list[Episode]:
    """Each task: hallucinate and build its context's graph (cached artifacts), then follow the plan."""
    if models.inverse is None:
        raise HtmError("executing a plan needs an inverse model; pass --inverse")
    inverse = load_inverse(models.inverse, device)
    episodes = []
    domains: dict[str, Domain] = {}
    with progress.bar("execute", len(tasks)) as advance:
        for task in tasks:
            domain = domains.setdefault(task.domain, make_domain(task.domain))
            context_image, _, _ = render_task(domain, task)
            started = time.perf_counter()
            nodes, graph = graph_for_task(store, models, context_image, settings, device)
            planner = make_planner(nodes.info, graph.info, models.connectivity, settings.plan, device)
            prepare_seconds = time.perf_counter() - started
            densify = denser_planner(store, models, context_image, settings, device)
            episode = run_episode(domain, task, planner, inverse, settings.execute, device, densify)
            episode.prepare_seconds, episode.graph_images = prepare_seconds, planner.graph.images
            episodes.append(episode)
            advance(success=f"{sum(e.success for e in episodes)}/{len(episodes)}")
    for domain in domains.values():
        domain.close()
    return episodes


def denser_planner(
    store: Store, models: Models, context_image: np.ndarray, settings: PlanningSettings, device: torch.device
) -> Densify | None:
    """Builds the planner over densify_factor times as many nodes of the context (None when off)."""
    if not settings.execute.densify_after:
        return None
    count = round(settings.hallucinate.n_samples * settings.execute.densify_factor)
    dense = dataclasses.replace(
        settings, hallucinate=dataclasses.replace(settings.hallucinate, n_samples=count)
    )

    def build() -> Planner:
        nodes, graph = graph_for_task(store, models, context_image, dense, device)
        return make_planner(nodes.info, graph.info, models.connectivity, dense.plan, device)

    return build


def aggregate(episodes: list[Episode]) -> dict[str, float]:
    """Means over tasks, and the success rate of each group of tasks the domain's labels pick out."""
    summary: dict[str, float] = {
        "tasks": len(episodes),
        "success_rate": float(np.mean([e.success for e in episodes])),
    }
    if all(e.success_tight is not None for e in episodes):
        summary["success_rate_tight"] = float(np.mean([bool(e.success_tight) for e in episodes]))
    summary["final_distance"] = float(np.mean([e.final_distance for e in episodes]))
    summary["steps"] = float(np.mean([e.steps for e in episodes]))
    summary["densified_rate"] = float(np.mean([e.densified_at is not None for e in episodes]))
    for group, members in label_groups(episodes).items():
        summary[f"{group}_tasks"] = len(members)
        summary[f"{group}_success_rate"] = (
            float(np.mean([e.success for e in members])) if members else float("nan")
        )
    for name in SCORE_NAMES:
        summary[name] = float(np.nanmean([e.mean_score(name) for e in episodes]))
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()}


def label_groups(episodes: list[Episode]) -> dict[str, list[Episode]]:
    """`x` -> the episodes whose bool label x is true; `x_v` -> those whose str label x is v."""
    groups: dict[str, list[Episode]] = {}
    for name in dict.fromkeys(name for e in episodes for name in e.labels):
        values = [e.labels.get(name) for e in episodes]
        if all(isinstance(value, bool) for value in values):
            groups[name] = [e for e, value in zip(episodes, values, strict=True) if value]
        else:
            for level in sorted({str(value) for value in values}):
                groups[f"{name}_{level}"] = [
                    e for e, value in zip(episodes, values, strict=True) if str(value) == level
                ]
    return groups


def per_stratum(tasks: list[Task], episodes: list[Episode]) -> dict[str, dict[str, float]]:
    """Task count and success rate of each stratum among labelled tasks (empty when none is labelled)."""
    groups: dict[str, list[bool]] = {}
    for task, episode in zip(tasks, episodes, strict=True):
        if task.stratum is not None:
            groups.setdefault(task.stratum, []).append(episode.success)
    return {
        name: {"tasks": len(results), "success_rate": round(float(np.mean(results)), 4)}
        for name, results in groups.items()
    }


def write_episode(group: h5py.Group, episode: Episode, with_frames: bool) -> None:
    if with_frames:
        write_images(group, "observations", np.stack(episode.observations))
    write_array(group, "states", np.stack(episode.states))
    write_array(group, "actions", np.stack(episode.actions) if episode.actions else episode.no_actions)
    write_images(group, "plan", episode.plans[0].images)
    for name, value in episode.summary().items():
        group.attrs[name] = value
    write_json_attr(group, "labels", sorted(episode.labels))


def execute(
    store: Store,
    tasks: list[Task],
    models: Models,
    settings: PlanningSettings,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = execute_spec(tasks[0].domain, tasks_digest(tasks), models, settings)
    episodes: list[Episode] = []

    def compute(work: Work) -> Writer:
        episodes.extend(run_tasks(store, tasks, models, settings, device))
        if len(episodes) == 1:
            work.summary = episodes[0].summary()
        else:
            work.summary = {
                "success": [e.success for e in episodes],
                "final_distance": [round(e.final_distance, 4) for e in episodes],
                **aggregate(episodes),
            }

        def write(f: h5py.File) -> None:
            for i, episode in enumerate(episodes):
                write_episode(f.create_group(f"task-{i:03d}"), episode, with_frames=True)

        return write

    outcome = run_stage(store, spec, compute, force=force)
    if episodes:
        write_media(outcome.info, episodes)
    return outcome


def media_paths(info: ArtifactInfo, index: int) -> tuple[str, str]:
    stem = info.path.with_suffix("")
    return f"{stem}-{index:03d}.mp4", f"{stem}-{index:03d}-plan.png"


def write_media(info: ArtifactInfo, episodes: list[Episode]) -> None:
    """A video of each executed trajectory and a strip of its first plan, beside the artifact."""
    from pathlib import Path

    size = domain_spec(info.domain).image_size
    for i, episode in enumerate(episodes):
        video, plan_png = media_paths(info, i)
        save_video(Path(video), np.stack(episode.observations))
        save_png(Path(plan_png), strip(display_size(episode.plans[0].images, size)))
