from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from stages.control.episode import Episode
from stages.control.execute import run_tasks
from stages.control.follower import STILL_LEVEL, Follower, run_episode, unchanged
from stages.control.metrics import aggregate
from stages.core.config import ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.domains.wall.geometry import INFLATED_HALF
from stages.nets.inverse import InverseModel
from stages.planning.planner import Graph, Planner, VisualPlan, make_planner
from stages.planning.task_graph import prepare_graph
from stages.settings.specs import Models, PlanningSettings
from tests.helpers import CPU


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


def test_the_inverse_model_gets_images_at_its_own_resolution() -> None:
    """An energy model (and so the plan's images) at 16 px with an inverse model at 8 px."""
    plan = VisualPlan(np.zeros((3, 16, 16, 3), np.uint8), [0, 1, 2], torch.zeros(3, 4), np.log(0.1), 1.0)
    planner = ScriptedPlanner([row([], length=3)])
    inverse = InverseModel(8, (4,), 2, 0.05)
    follower = Follower(planner, inverse, np.zeros((16, 16, 3), np.uint8), CPU)  # type: ignore[arg-type]
    action = follower.act(np.zeros((16, 16, 3), np.uint8), plan)
    assert action.shape == (2,) and np.all(np.abs(action) <= 0.05)


class FlippingBins:
    """A binned inverse model whose likeliest value swaps between the two ends at every call."""

    bins, history, hparams, kind_head = 5, 0, {"image_size": 8}, None
    values = torch.linspace(-0.05, 0.05, 5)

    def __init__(self) -> None:
        self.calls = 0

    def logits(self, *images: torch.Tensor | None) -> torch.Tensor:
        self.calls += 1
        ends = [4.0, 0.0, 0.0, 0.0, 3.0] if self.calls % 2 else [3.0, 0.0, 0.0, 0.0, 4.0]
        return torch.tensor([[ends, ends]])

    def __call__(self, *images: torch.Tensor | None) -> torch.Tensor:
        return self.values[self.logits().argmax(-1)]


def test_holding_a_way_keeps_each_components_side_where_the_likeliest_value_flips() -> None:
    plan = plan_of(3, threshold=np.log(0.1))
    obs = np.zeros((8, 8, 3), np.uint8)
    actions = {}
    for hold in (False, True):
        planner = ScriptedPlanner([row([], length=3) for _ in range(6)])
        follower = Follower(planner, FlippingBins(), obs, CPU, hold_way=hold)  # type: ignore[arg-type]
        actions[hold] = np.stack([follower.act(obs, plan) for _ in range(6)])
    assert np.all(actions[False][::2] < 0) and np.all(actions[False][1::2] > 0)
    held = actions[True]
    assert np.all(np.abs(held) == 0.05) and (np.all(held > 0) or np.all(held < 0))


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
    assert episode.labels == {"blocked": True}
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


def test_stalls_grow_the_tasks_graph_with_the_cvaes_nodes_between(tiny_pipeline, tmp_path: Path) -> None:
    """Stalls every 2 steps on the tiny models: each adds nodes between observation and waypoint, so the
    episode's last plan is made over more nodes than its graph artifact holds."""
    store = tiny_pipeline.copy_store(tmp_path / "store")
    task = held_out_task(make_domain("wall"), "test", 0)
    models = Models(tiny_pipeline.cvae, tiny_pipeline.connectivity, tiny_pipeline.inverse)
    config = settings(max_steps=8, stall_steps=2, refine_nodes=6, densify_after=0)
    [episode] = run_tasks(store, [task], models, config, CPU)
    graph_nodes = len(episode.graph_images)
    assert 0 < episode.refined_nodes <= 6 * (len(episode.plans) - 1)
    assert episode.plans[-1].nodes[0] == graph_nodes + episode.refined_nodes


class LineModel:
    """A stand-in energy model on a line: an image's z is its first pixel's brightness, and
    log f(a -> b) = -50 (z_a - z_b)^2, so only near neighbours are strongly linked."""

    def embed(self, images: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
        return images[:, :1, 0, 0]

    def log_scores(self, z_from: torch.Tensor, z_to: torch.Tensor) -> torch.Tensor:
        return -50.0 * (z_from - z_to.T) ** 2


def line_planner(positions: list[float]) -> Planner:
    model = LineModel()
    z = torch.tensor(positions, dtype=torch.float32)[:, None]
    graph = Graph(
        np.zeros((len(positions), 8, 8, 3), np.uint8),
        np.zeros((8, 8, 3), np.uint8),
        z,
        model.log_scores(z, z).numpy(),
    )
    return Planner(graph, model, "density", PlanConfig(), CPU)  # type: ignore[arg-type]


def grey(level: int) -> np.ndarray:
    return np.full((8, 8, 3), level, np.uint8)


def test_plan_never_passes_through_avoided_nodes() -> None:
    planner = line_planner([0.1 * i for i in range(1, 10)])
    first = planner.plan(grey(0), grey(255))
    assert first.nodes == [9, *range(9), 10]
    detour = planner.plan(grey(0), grey(255), avoid=[4, 5])
    assert detour.nodes == [9, 0, 1, 2, 3, 6, 7, 8, 10]
    assert len(detour.images) == len(detour.embeddings) == len(detour.nodes)


@dataclass
class StuckPlanner:
    """Plans start -> the two lowest graph nodes not avoided -> goal; the observation never links to any."""

    graph: Graph
    calls: list[list[int]] = field(default_factory=list)

    @property
    def size(self) -> int:
        return len(self.graph.images)

    def plan(self, start: np.ndarray, goal: np.ndarray, avoid: Collection[int] = ()) -> VisualPlan:
        self.calls.append(list(avoid))
        free = [i for i in range(self.size) if i not in set(avoid)][:2]
        nodes = [self.size, *free, self.size + 1]
        return VisualPlan(
            np.zeros((len(nodes), 32, 32, 3), np.uint8), nodes, torch.zeros(len(nodes), 1), 0.0, 1.0
        )

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return torch.zeros(len(images), 1)

    def alike(self, node: int, threshold: float) -> list[int]:
        """Node k looks like node k + 5."""
        return [node, node + 5] if node < 5 else [node]

    def log_p_to_plan(self, z: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        return np.full(len(plan.nodes), -50.0)

    def with_nodes(self, images: np.ndarray) -> tuple[StuckPlanner, int]:
        size = self.size + len(images)
        blank = np.zeros((size, 32, 32, 3), np.uint8)
        grown = Graph(blank, self.graph.context, torch.zeros(size, 1), np.zeros((size, size)))
        return type(self)(grown, self.calls), len(images)


class TwoNodesBetween:
    """Stands in for the refiner: two blank images between any two (`count` of them, when asked for)."""

    def nodes_for(self, first: np.ndarray, second: np.ndarray, planner: object, count: int = 0) -> np.ndarray:
        return np.zeros((count or 2, 32, 32, 3), np.uint8)


class StuckOnGoalPlanner(StuckPlanner):
    """Like StuckPlanner, but the observation links to every waypoint and never to the goal."""

    def log_p_to_plan(self, z: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        return np.array([0.0] * (len(plan.nodes) - 1) + [-50.0])


def stuck_planner(planner_type: type[StuckPlanner] = StuckPlanner, size: int = 10) -> StuckPlanner:
    images, context = np.zeros((size, 32, 32, 3), np.uint8), np.zeros((32, 32, 3), np.uint8)
    return planner_type(Graph(images, context, torch.zeros(size, 1), np.zeros((size, size))))


def stuck_episode(
    avoid_stalled: bool,
    avoid_alike: bool = False,
    planner_type: type[StuckPlanner] = StuckPlanner,
    densify: Callable[[], StuckPlanner] | None = None,
    densify_after: int = 2,
    refiner: TwoNodesBetween | None = None,
    still_agent: bool = False,
    **execute: int,
) -> tuple[Episode, StuckPlanner]:
    """12 steps on a plan the controller never advances along, replanning after every 3."""
    planner = stuck_planner(planner_type)
    domain = make_domain("wall")
    limits = {"max_steps": 12, "replan_every": 1000, "stall_steps": 3} | execute
    config = ExecuteConfig(
        **limits, avoid_stalled=avoid_stalled, avoid_alike=avoid_alike, densify_after=densify_after
    )
    inverse = InverseModel(32, (8,), 2, 0.05)
    if still_agent:
        for parameter in inverse.parameters():  # acts with zero force: the block never moves
            torch.nn.init.zeros_(parameter)
    task = held_out_task(domain, "test", 0)
    episode = run_episode(domain, task, planner, inverse, config, CPU, densify, refiner)  # type: ignore[arg-type]
    domain.close()
    return episode, planner


def test_the_second_stall_switches_to_a_denser_graph_once() -> None:
    dense = stuck_planner(size=20)
    episode, sparse = stuck_episode(avoid_stalled=True, densify=lambda: dense)
    assert sparse.calls == [[], [0]]
    assert dense.calls == [[], [0]]
    assert episode.densified_at == 6 and episode.avoided == [0]
    assert [plan.nodes[0] for plan in episode.plans] == [10, 10, 20, 20]
    assert episode.summary()["densified"] is True


def test_each_stall_adds_the_refiners_nodes_and_the_next_plan_is_made_over_them() -> None:
    episode, _ = stuck_episode(avoid_stalled=True, refiner=TwoNodesBetween(), densify_after=0, refine_nodes=2)
    assert episode.refined_nodes == 6 and episode.summary()["refined_nodes"] == 6
    assert [plan.nodes[0] for plan in episode.plans] == [10, 12, 14, 16]
    assert episode.avoided == [0, 1, 2]


def test_task_nodes_join_the_graph_before_the_first_plan_and_stalls_add_none_without_refine_nodes() -> None:
    episode, _ = stuck_episode(avoid_stalled=True, refiner=TwoNodesBetween(), densify_after=0, task_nodes=3)
    assert episode.refined_nodes == 3
    assert [plan.nodes[0] for plan in episode.plans] == [13, 13, 13, 13]


def test_densification_is_off_at_zero_stalls() -> None:
    dense = stuck_planner(size=20)
    episode, sparse = stuck_episode(avoid_stalled=True, densify=lambda: dense, densify_after=0)
    assert dense.calls == [] and len(sparse.calls) == 4
    assert episode.densified_at is None and episode.summary()["densified"] is False


def test_a_waypoint_the_controller_stalls_on_is_avoided_afterwards() -> None:
    episode, planner = stuck_episode(avoid_stalled=True)
    assert episode.avoided == [0, 1, 2]
    assert planner.calls == [[], [0], [0, 1], [0, 1, 2]]
    assert [plan.nodes[1] for plan in episode.plans] == [0, 1, 2, 3]


def test_an_observation_is_unchanged_up_to_a_small_change_of_any_pixel() -> None:
    image = np.full((8, 8, 3), 100, np.uint8)
    moved = image.copy()
    moved[3, 4, 1] += STILL_LEVEL
    assert unchanged(image, moved)
    moved[3, 4, 1] += 1
    assert not unchanged(image, moved) and not unchanged(moved, image)


def test_an_observation_that_does_not_change_is_a_stall_even_between_periodic_replans() -> None:
    frozen = {"replan_every": 2, "stall_steps": 1000}
    episode, planner = stuck_episode(avoid_stalled=True, still_agent=True, **frozen, freeze_steps=3)
    assert episode.avoided == [0, 1, 2] and planner.calls[-1] == [0, 1, 2]
    assert all(np.array_equal(o, episode.observations[0]) for o in episode.observations)
    unwatched, _ = stuck_episode(avoid_stalled=True, still_agent=True, **frozen, freeze_steps=0)
    assert unwatched.avoided == [] and len(unwatched.plans) == 6


def test_stalled_waypoints_stay_in_plans_when_avoidance_is_off() -> None:
    episode, planner = stuck_episode(avoid_stalled=False)
    assert episode.avoided == [] and planner.calls == [[], [], [], []]


def finished(success: bool, labels: dict, tight: bool | None = None) -> Episode:
    episode = Episode([], [], success=success, success_tight=tight, final_distance=0.5, labels=labels)
    episode.scores.append({"fidelity": 1.0, "feasibility": 0.5, "completeness": 1.0})
    return episode


def test_aggregate_groups_tasks_by_their_labels() -> None:
    episodes = [
        finished(True, {"blocked": True, "detour": "pocket"}),
        finished(False, {"blocked": True, "detour": "around"}),
        finished(True, {"blocked": False, "detour": "none"}),
    ]
    summary = aggregate(episodes)
    assert summary["blocked_tasks"] == 2 and summary["blocked_success_rate"] == 0.5
    assert summary["detour_pocket_tasks"] == 1 and summary["detour_pocket_success_rate"] == 1.0
    assert summary["detour_around_success_rate"] == 0.0
    assert "success_rate_tight" not in summary
    assert summary["feasibility"] == 0.5


def test_aggregate_reports_the_tight_success_rate_when_the_domain_has_one() -> None:
    summary = aggregate([finished(True, {}, tight=True), finished(True, {}, tight=False)])
    assert summary["success_rate"] == 1.0 and summary["success_rate_tight"] == 0.5
    assert finished(True, {}, tight=False).summary()["success_tight"] is False


def test_a_stall_clears_the_waypoints_look_alikes_too() -> None:
    episode, planner = stuck_episode(avoid_stalled=True, avoid_alike=True)
    assert episode.avoided == [0, 5, 1, 6, 2, 7]
    assert planner.calls == [[], [0, 5], [0, 5, 1, 6], [0, 5, 1, 6, 2, 7]]


def test_look_alikes_are_the_nodes_linked_both_ways() -> None:
    planner = line_planner([0.1, 0.11, 0.12, 0.5, 0.51, 0.9])
    assert planner.alike(0, np.log(0.2)) == [0, 1, 2]
    assert planner.alike(3, np.log(0.2)) == [3, 4]
    assert planner.alike(5, np.log(0.2)) == [5]


def test_a_stall_on_the_goal_clears_the_waypoint_the_failed_edge_leaves_from() -> None:
    episode, planner = stuck_episode(avoid_stalled=True, planner_type=StuckOnGoalPlanner)
    assert all(plan.nodes[-1] == planner.size + 1 for plan in episode.plans)
    assert episode.avoided and episode.avoided == [plan.nodes[-2] for plan in episode.plans[:-1]]
