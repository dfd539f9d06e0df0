from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from stages.config import ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.domains import make_domain
from stages.domains.wall import INFLATED_HALF
from stages.execute import Follower, run_episode, run_tasks
from stages.nets import InverseModel
from stages.plan import VisualPlan, make_planner, prepare_graph
from stages.specs import Models, PlanningSettings
from stages.tasks import held_out_task, render_task

CPU = torch.device("cpu")


@dataclass
class ScriptedPlanner:
    """Returns prepared log p(o -> plan[m]) rows, one per call."""

    rows: list[np.ndarray]
    size: int = 100

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return torch.zeros(len(images), 4)

    def log_p_to_plan(self, z: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        return self.rows.pop(0)


def plan_of(length: int, threshold: float) -> VisualPlan:
    images = np.zeros((length, 8, 8, 3), np.uint8)
    return VisualPlan(images, list(range(length)), torch.zeros(length, 4), threshold, 1.0)


def row(linked: list[int], length: int = 6) -> np.ndarray:
    values = np.full(length, np.log(0.01))
    values[linked] = np.log(0.5)
    return values


def test_waypoint_advances_past_the_furthest_reached_image_and_never_back() -> None:
    plan = plan_of(6, threshold=np.log(0.1))
    planner = ScriptedPlanner([row([1]), row([1, 2, 3]), row([1]), row([]), row([5])])
    inverse = InverseModel(8, (4,), 2, 0.05)
    follower = Follower(planner, inverse, np.zeros((8, 8, 3), np.uint8), CPU, lookahead=5)  # type: ignore[arg-type]
    obs = np.zeros((8, 8, 3), np.uint8)
    targets = [follower.advance(obs, plan) for _ in range(5)]
    assert targets == [2, 4, 4, 4, 5]


def test_lookahead_bounds_the_skip() -> None:
    plan = plan_of(6, threshold=np.log(0.1))
    planner = ScriptedPlanner([row([1, 2, 3, 4, 5]), row([5])])
    follower = Follower(
        planner, InverseModel(8, (4,), 2, 0.05), np.zeros((8, 8, 3), np.uint8), CPU, lookahead=1
    )  # type: ignore[arg-type]
    obs = np.zeros((8, 8, 3), np.uint8)
    assert [follower.advance(obs, plan) for _ in range(2)] == [3, 3]


def test_unpruned_plan_uses_an_above_uniform_link_threshold() -> None:
    planner = ScriptedPlanner([], size=100)
    follower = Follower(
        planner, InverseModel(8, (4,), 2, 0.05), np.zeros((8, 8, 3), np.uint8), CPU, lookahead=2
    )  # type: ignore[arg-type]
    assert follower.reach_threshold(plan_of(3, -np.inf)) == np.log(1 / 100)


def settings(**execute: int) -> PlanningSettings:
    return PlanningSettings(
        HallucinateConfig(n_samples=30), GraphConfig(), PlanConfig(), ExecuteConfig(**execute), seed=0
    )


def test_closed_loop_episode_respects_limits_and_physics(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    domain = make_domain("wall")
    task = held_out_task(domain, "test", 0)
    context, _, _ = render_task(domain, task)
    cfg = settings(max_steps=30, replan_every=10)
    nodes, graph = prepare_graph(
        store, tiny_pipeline.cvae, tiny_pipeline.connectivity, context, cfg.hallucinate, cfg.graph, 0, CPU
    )
    planner = make_planner(nodes.info, graph.info, tiny_pipeline.connectivity, cfg.plan, CPU)
    inverse = InverseModel(32, (8, 16, 32), 2, 0.05)
    episode = run_episode(domain, task, planner, inverse, cfg.execute, CPU)
    assert episode.steps <= 30
    assert len(episode.observations) == episode.steps + 1 == len(episode.states)
    if not episode.success:
        assert episode.steps == 30 and len(episode.plans) >= 3
    states = np.stack(episode.states)
    assert not np.any(np.all(np.abs(states - task.context) < INFLATED_HALF, axis=-1))
    assert np.all(np.abs(np.stack(episode.actions)) <= 0.05 + 1e-6)
    assert episode.blocked
    for plan in episode.plans:
        assert plan.nodes[0] == len(planner.graph.images) and plan.nodes[-1] == len(planner.graph.images) + 1
    assert set(episode.scores[0]) == {"fidelity", "feasibility", "completeness"}


def test_tasks_in_one_context_share_its_graph(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    domain = make_domain("wall")
    first = held_out_task(domain, "test", 1)
    second = type(first)("wall", first.context, first.goal, first.start)
    models = Models(tiny_pipeline.cvae, tiny_pipeline.connectivity, tiny_pipeline.inverse)
    episodes = run_tasks(store, [first, second], models, settings(max_steps=5), CPU)
    assert len(episodes) == 2
    assert len(store.list_artifacts("nodes")) == 1 and len(store.list_artifacts("graph")) == 1
