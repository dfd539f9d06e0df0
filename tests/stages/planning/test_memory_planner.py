import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from stages.core.config import GraphConfig, PlanConfig
from stages.nets.connectivity import Connectivity
from stages.planning.build_graph import embed
from stages.planning.build_memory import Memory
from stages.planning.memory_edges import following_frames, memory_edges
from stages.planning.memory_planner import MemoryPlanner

SIZE = 16


@pytest.fixture
def planner() -> MemoryPlanner:
    torch.manual_seed(0)
    model = Connectivity(SIZE, 8, (8, 8)).eval()
    frames = np.random.default_rng(0).integers(0, 255, size=(60, SIZE, SIZE, 3), dtype=np.uint8)
    context = np.zeros((SIZE, SIZE, 3), np.uint8)
    with torch.no_grad():
        z = embed(model, frames, context, torch.device("cpu"))
        edges = memory_edges(z, model.W, following_frames((1, 6, 10)), 4)
    memory = Memory(z.numpy(), edges, context, (1, 6, 10))
    config = GraphConfig(memory=True, join_k=4)
    return MemoryPlanner(memory, lambda flat: frames[flat], model, config, PlanConfig(), torch.device("cpu"))


def test_a_plan_runs_from_the_start_image_through_frames_to_the_goal_image(planner: MemoryPlanner) -> None:
    start, goal = np.full((SIZE, SIZE, 3), 10, np.uint8), np.full((SIZE, SIZE, 3), 200, np.uint8)
    plan = planner.plan(start, goal)
    assert plan.nodes[0] == 60 and plan.nodes[-1] == 61
    assert np.array_equal(plan.images[0], start) and np.array_equal(plan.images[-1], goal)
    inner = plan.nodes[1:-1]
    assert all(0 <= node < 60 for node in inner)
    assert np.array_equal(plan.images[1:-1], planner.frames(np.array(inner, np.int64)))
    assert len(plan.embeddings) == len(plan.nodes)
    again = planner.plan(start, goal, avoid=inner)
    assert not set(again.nodes) & set(inner)


def test_links_to_the_plan_are_log_probabilities(planner: MemoryPlanner) -> None:
    plan = planner.plan(np.zeros((SIZE, SIZE, 3), np.uint8), np.full((SIZE, SIZE, 3), 255, np.uint8))
    z = planner.embed(plan.images[:1])[0]
    log_p = planner.log_p_to_plan(z, plan)
    assert log_p.shape == (len(plan.nodes),) and np.all(log_p <= 0)


def test_alike_holds_the_node_and_nothing_at_an_unreachable_threshold(planner: MemoryPlanner) -> None:
    assert planner.alike(5, 1.0) == [5]
    assert 5 in planner.alike(5, -1e9) and len(planner.alike(5, -1e9)) == 60


def test_refining_a_memory_graph_is_refused(planner: MemoryPlanner) -> None:
    with pytest.raises(HtmError, match="every frame already"):
        planner.with_nodes(np.zeros((1, SIZE, SIZE, 3), np.uint8))
