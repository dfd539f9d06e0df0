"""`htm execute`: follow a visual plan in the simulator with the inverse model, replanning as it goes."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import h5py
import numpy as np
import torch

from artifacts.h5io import write_array, write_images
from artifacts.store import ArtifactInfo, Store
from stages import progress
from stages.config import ExecuteConfig
from stages.domains import make_domain
from stages.domains.base import Domain
from stages.images import display_size, resize, save_png, save_video, strip
from stages.models import load_inverse
from stages.nets import InverseModel, to_tensor
from stages.plan import Planner, VisualPlan, make_planner, prepare_graph
from stages.plan_scores import SceneGeometry, score_plan
from stages.runner import StageOutcome, Work, Writer, run_stage
from stages.specs import Models, PlanningSettings, execute_spec
from stages.tasks import Task, render_task, tasks_digest


@dataclass(frozen=True)
class Limits:
    max_steps: int
    replan_every: int
    threshold: float
    stall_steps: int

    @classmethod
    def of(cls, config: ExecuteConfig, task: Task, domain: Domain) -> Limits:
        return cls(
            max_steps=config.max_steps or task.max_steps or domain.max_steps,
            replan_every=config.replan_every or task.replan_every or domain.replan_every,
            threshold=config.threshold or task.threshold or domain.success_threshold,
            stall_steps=config.stall_steps,
        )


@dataclass
class Episode:
    observations: list[np.ndarray]
    states: list[np.ndarray]
    actions: list[np.ndarray] = field(default_factory=list)
    plans: list[VisualPlan] = field(default_factory=list)
    scores: list[dict[str, float]] = field(default_factory=list)
    success: bool = False
    final_distance: float = float("inf")
    blocked: bool = False
    avoided: list[int] = field(default_factory=list)
    """Graph nodes left out of later plans because the controller stalled on them, in order."""
    plan_seconds: list[float] = field(default_factory=list)
    """Wall time of each plan (graph search, or the search over action sequences)."""
    prepare_seconds: float = 0.0
    """Wall time spent once per task before the first plan (hallucinating and building the graph)."""
    graph_images: np.ndarray | None = None
    """The graph's node images the plans were drawn from, for pictures of the plan; None without a graph."""

    @property
    def steps(self) -> int:
        return len(self.actions)

    def mean_score(self, name: str) -> float:
        return float(np.mean([s[name] for s in self.scores])) if self.scores else float("nan")

    def summary(self) -> dict[str, float | bool | int]:
        return {
            "success": self.success,
            "final_distance": round(self.final_distance, 4),
            "steps": self.steps,
            "replans": len(self.plans) - 1,
            "avoided": len(self.avoided),
            "blocked": self.blocked,
            **{name: round(self.mean_score(name), 4) for name in ("fidelity", "feasibility", "completeness")},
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
        self.context = to_tensor(context[None], device)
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
        batch = to_tensor(np.stack([obs, target]), self.device)
        return self.inverse(batch[:1], batch[1:], self.context)[0].cpu().numpy()


def geometry_for(domain: Domain, image_size: int) -> SceneGeometry:
    return SceneGeometry(metres_per_pixel=domain.metres_per_pixel * domain.image_size / image_size)


def run_episode(
    domain: Domain,
    task: Task,
    planner: Planner,
    inverse: InverseModel,
    config: ExecuteConfig,
    device: torch.device,
) -> Episode:
    limits = Limits.of(config, task, domain)
    size = planner.graph.images.shape[1]
    context_full, start_full, goal_full = render_task(domain, task)
    context, goal = resize(context_full, size), resize(goal_full, size)
    geometry = geometry_for(domain, size)
    follower = Follower(planner, inverse, context, device, config.lookahead, config.reach_margin)
    episode = Episode(
        [start_full], [task.start.copy()], blocked=domain.is_blocked(task.context, task.start, task.goal)
    )

    def replan(obs: np.ndarray) -> VisualPlan:
        started = time.perf_counter()
        plan = planner.plan(obs, goal, avoid=episode.avoided)
        episode.plan_seconds.append(time.perf_counter() - started)
        episode.plans.append(plan)
        episode.scores.append(vars(score_plan(plan.images, context, goal, geometry)))
        follower.target = 1
        return plan

    obs = resize(start_full, size)
    plan = replan(obs)
    stalled, last_target = 0, follower.target
    for step in range(limits.max_steps):
        if domain.distance(episode.states[-1], task.goal) <= limits.threshold:
            break
        is_stalled = stalled >= limits.stall_steps
        if step and (step % limits.replan_every == 0 or is_stalled):
            stuck_on = plan.nodes[follower.target]
            if config.avoid_stalled and is_stalled and stuck_on < planner.size:
                episode.avoided.append(stuck_on)
            plan, stalled = replan(obs), 0
            last_target = follower.target
        action = follower.act(obs, plan)
        stalled = 0 if follower.target > last_target else stalled + 1
        last_target = follower.target
        episode.actions.append(action.astype(np.float32))
        episode.states.append(domain.step(action).copy())
        episode.observations.append(domain.render())
        obs = resize(episode.observations[-1], size)
    episode.final_distance = domain.distance(episode.states[-1], task.goal)
    episode.success = episode.final_distance <= limits.threshold
    return episode


def run_tasks(
    store: Store, tasks: list[Task], models: Models, settings: PlanningSettings, device: torch.device
) -> list[Episode]:
    """Each task: hallucinate and build its context's graph (cached artifacts), then follow the plan."""
    inverse = load_inverse(models.inverse, device)
    episodes = []
    domains: dict[str, Domain] = {}
    with progress.bar("execute", len(tasks)) as advance:
        for task in tasks:
            domain = domains.setdefault(task.domain, make_domain(task.domain))
            context_image, _, _ = render_task(domain, task)
            started = time.perf_counter()
            nodes, graph = prepare_graph(
                store,
                models.cvae,
                models.connectivity,
                context_image,
                settings.hallucinate,
                settings.graph,
                settings.seed,
                device,
            )
            planner = make_planner(nodes.info, graph.info, models.connectivity, settings.plan, device)
            prepare_seconds = time.perf_counter() - started
            episode = run_episode(domain, task, planner, inverse, settings.execute, device)
            episode.prepare_seconds, episode.graph_images = prepare_seconds, planner.graph.images
            episodes.append(episode)
            advance(success=f"{sum(e.success for e in episodes)}/{len(episodes)}")
    for domain in domains.values():
        domain.close()
    return episodes


def aggregate(episodes: list[Episode]) -> dict[str, float]:
    """Means over tasks, and the success rate on tasks whose straight line is blocked."""
    blocked = [e for e in episodes if e.blocked]
    summary = {
        "tasks": len(episodes),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "final_distance": float(np.mean([e.final_distance for e in episodes])),
        "steps": float(np.mean([e.steps for e in episodes])),
        "blocked_tasks": len(blocked),
        "blocked_success_rate": float(np.mean([e.success for e in blocked])) if blocked else float("nan"),
    }
    for name in ("fidelity", "feasibility", "completeness"):
        summary[name] = float(np.nanmean([e.mean_score(name) for e in episodes]))
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()}


def write_episode(group: h5py.Group, episode: Episode, with_frames: bool) -> None:
    if with_frames:
        write_images(group, "observations", np.stack(episode.observations))
    write_array(group, "states", np.stack(episode.states))
    write_array(
        group, "actions", np.stack(episode.actions) if episode.actions else np.zeros((0, 2), np.float32)
    )
    write_images(group, "plan", episode.plans[0].images)
    for name, value in episode.summary().items():
        group.attrs[name] = value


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

    for i, episode in enumerate(episodes):
        video, plan_png = media_paths(info, i)
        save_video(Path(video), np.stack(episode.observations))
        save_png(Path(plan_png), strip(display_size(episode.plans[0].images, 64)))
