"""Nodes where a task is, out of every frame of a dataset: those linked most strongly from the start (half)
and to the goal (half)."""

from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.store import ArtifactInfo
from stages.core.config import PlanConfig
from stages.planning.frame_pool import FramePool
from stages.planning.planner import Graph, Planner
from tests.helpers import CPU
from tests.stages.planning.test_refine import PlausibleLine, grey

LEVELS = np.linspace(0.0, 1.0, 11)


def grey_pool() -> FramePool:
    return FramePool(np.stack([grey(level) for level in LEVELS]), count=4)


def line_planner() -> Planner:
    graph = Graph(grey(0.5)[None], grey(0), torch.tensor([[0.5]]), np.zeros((1, 1)))
    return Planner(graph, PlausibleLine(), "density", PlanConfig(), CPU)  # type: ignore[arg-type]


def levels(frames: np.ndarray) -> list[float]:
    return sorted(round(float(level), 1) for level in frames[:, 0, 0, 0] / 255)


def test_the_frames_nearest_the_start_and_the_goal_are_taken_half_each() -> None:
    nodes = grey_pool().nodes_for(grey(0.12), grey(0.91), line_planner())
    assert levels(nodes) == [0.1, 0.2, 0.9, 1.0]


def test_a_count_asked_for_overrides_the_pools_own() -> None:
    assert levels(grey_pool().nodes_for(grey(0.12), grey(0.91), line_planner(), count=2)) == [0.1, 0.9]


def test_the_pool_holds_every_frame_of_the_dataset_at_the_planners_size(tmp_path: Path) -> None:
    observations = np.random.default_rng(0).integers(0, 256, (2, 3, 4, 16, 16, 3), dtype=np.uint8)
    path = tmp_path / "dataset.h5"
    with h5py.File(path, "w") as f:
        f["observations"] = observations
    dataset = ArtifactInfo(path, "dataset", "dataset-0", "0", "collect", {}, {}, "", 0.0, "1")
    pool = FramePool.of(dataset, 8, count=3)
    assert pool.frames.shape == (24, 8, 8, 3) and pool.count == 3
