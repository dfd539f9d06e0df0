"""One executed task: its limits, its record, and how its outcome is scored."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stages.core.config import ExecuteConfig
from stages.data.tasks import Task, render_task
from stages.domains.base import SCORE_NAMES, Domain, DomainSpec, TaskLabels
from stages.planning.planner import VisualPlan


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
    refined_nodes: int = 0
    """Nodes added to the graph between the observation and the waypoint at the episode's stalls."""
    turn_steps: int = 0
    """Steps whose torques turned the agent onto the goal's orientation or a waypoint's (`turn_to`)."""

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def no_actions(self) -> np.ndarray:
        return np.zeros((0, self.action_dim), np.float32)

    @property
    def first_plan_feasible(self) -> bool:
        """Whether the first plan passes the domain's feasibility check: every one of its transitions is
        feasible (a feasibility score of exactly 1)."""
        return bool(self.scores) and self.scores[0]["feasibility"] == 1.0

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
            "refined_nodes": self.refined_nodes,
            "turn_steps": self.turn_steps,
            **self.labels,
            **{name: round(self.mean_score(name), 4) for name in SCORE_NAMES},
        }


def score_outcome(episode: Episode, domain: Domain, task: Task, limits: Limits) -> None:
    """Final and closest distance of a finished episode, and its success at each threshold."""
    distances = [domain.distance(state, task.goal) for state in episode.states]
    episode.final_distance, episode.closest_distance = distances[-1], min(distances)
    episode.success = episode.closest_distance <= limits.threshold
    if limits.tight_threshold is not None:
        episode.success_tight = episode.closest_distance <= limits.tight_threshold


@dataclass(frozen=True)
class TaskImages:
    """A task's images at the domain's render size."""

    context: np.ndarray
    start: np.ndarray
    goal: np.ndarray


def begin_episode(domain: Domain, task: Task) -> tuple[Episode, TaskImages]:
    """The simulator reset to the task's start, the episode's record holding that first frame and state,
    and the task's images."""
    context, start, goal = render_task(domain, task)
    labels = domain.task_labels(task.context, task.start, task.goal)
    episode = Episode([start], [task.start.copy()], labels=labels, action_dim=domain.spec.action_dim)
    return episode, TaskImages(context, start, goal)
