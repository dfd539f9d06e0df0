"""Arm facts and defaults: one environment (graphs over dataset frames, no CVAE), hand moves of 3 cm per
unit action, 300 steps per task, 14 test tasks."""

from __future__ import annotations

from typing import Any

import numpy as np

from stages.core.config import (
    CollectConfig,
    CpcConfig,
    EvaluateConfig,
    ExecuteConfig,
    GraphConfig,
    InverseConfig,
)
from stages.domains.base import DomainSpec
from stages.domains.one_environment import ONE_BATCH_OF_FRAMES, REAL_FRAMES_ONLY

GRASP_RADIUS = 0.04
"""The gripper grasps the block as soon as the hand's centre comes within this horizontal distance of the
block's centre (checked after every physics step); the block is then welded to the hand and never let go."""

_QUICK_CPC: dict[str, Any] = {
    **REAL_FRAMES_ONLY,
    **ONE_BATCH_OF_FRAMES,
    "max_k": 10,
    "epochs": 30,
    "positives_within_stratum": True,
    "altered_negatives": 1,
}
"""Positives up to 10 steps ahead (30 cm of hand travel) and five times the shared preset's updates: with
positives of 1-2 steps every step across the wall is longer than any positive, so the wall never enters the
loss, and a briefly trained model scores steps by how far the hand moves whatever lies between. One batch
of 128 anchors and 256 other frames, since there is one environment to draw them from: each anchor meets
384 candidates instead of 32, among them frames with the hand near its own and the block elsewhere. A free
block's positives end at its grasp, and each positive is also shown with the block moved as a negative, so
that the model links a free block only to frames that show it where it lies (block sensitivity 0.996
against 0.633; docs/experiments/2026-12-25-arm-grasps-on-the-data-steps.md)."""


def _block_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """`moved.block_moved`, imported when first used: it locates the block through the camera, which
    loads the simulator."""
    from stages.domains.arm.moved import block_moved

    return block_moved(images, rng)


def _hand_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """`moved.hand_moved`, imported when first used, as `_block_moved`."""
    from stages.domains.arm.moved import hand_moved

    return hand_moved(images, rng)


def holds_block(states: np.ndarray) -> np.ndarray:
    """Per state (..., 4): is the block within the grasp radius of the hand (the grasp rule makes that
    the same as held)."""
    states = np.asarray(states, np.float64)
    return np.hypot(states[..., 2] - states[..., 0], states[..., 3] - states[..., 1]) < GRASP_RADIUS


def _block_free(states: np.ndarray) -> np.ndarray:
    """1 where the block lies free, 0 where it is held."""
    return (~holds_block(states)).astype(np.int64)


_QUICK_COLLECT: dict[str, Any] = {"n_contexts": 1, "n_trajectories": 1000, "trajectory_length": 16}
"""1,000 trajectories of 16 steps (17,000 frames, 500 of them starting with the block free): five times
the pick-ups of 200 trajectories of 50 steps, so that a test task's free block more often lies near one
the data shows taken where it lay."""

_QUICK_INVERSE: dict[str, Any] = {"epochs": 20, "encoder": "keypoints", "kind_head": True}
"""The keypoint encoder's inverse model reached the goal in 19 of 42 tasks over three seeds, against 13 with
stride-2 convolutions and the same plans (docs/experiments/2026-12-21-keypoint-encoder-full-length.md). Its
kind head keeps the controller on a plan's grasp until the image shows the block held: the hand otherwise
stopped 4.7-6 cm short of the block, outside the grasp radius, and went on to the carrying waypoints
(docs/experiments/2026-12-25-arm-wait-for-the-grasp.md)."""

_QUICK_MEMORY: dict[str, Any] = {
    "reject_implausible": False,
    "memory": True,
    "memory_k": 32,
    "memory_within_kind": True,
}
"""Plans over a memory graph of every dataset frame (the data's own steps as edges, 32 shortcuts a frame)
instead of 1,000 random frames: on seeds 0, 1 and 2, 10, 11 and 10 feasible first plans of 14 against 4, 11
and 7 (docs/experiments/2026-12-24-arm-memory-graph.md). No shortcut joins a free block's frame to a held
block's, so that a grasp enters a plan only on the data's own steps (seed 0: 13 feasible first plans of 14
against 9; docs/experiments/2026-12-25-arm-grasps-on-the-data-steps.md)."""

_DENSE_PLAN_CONTROL: dict[str, Any] = {"lookahead": 10, "reach_margin": -1.0}
"""A memory plan moves one data step at a time: the controller heads for the waypoint after the farthest of
the next ten it already links to (margin -1: a little below the plan's own edges). With the memory graph,
7, 6 and 8 executions of 14 reached the goal on seeds 0, 1 and 2, against 3, 4 and 4 over random frames."""

SPEC = DomainSpec(
    name="arm",
    action_dim=2,
    action_bound=1.0,
    context_dim=0,
    state_dim=4,
    image_size=64,
    success_threshold=0.06,
    max_steps=300,
    replan_every=100,
    nodes_from_frames=True,
    altered=_block_moved,
    sensitivity_copies={"block": _block_moved, "hand": _hand_moved},
    anchor_strata=_block_free,
    data_revision=1,
    presets={
        "tiny": {
            CollectConfig: {"n_contexts": 1, "n_trajectories": 12, "trajectory_length": 10},
            CpcConfig: REAL_FRAMES_ONLY,
            InverseConfig: {"encoder": "keypoints", "kind_head": True},
            GraphConfig: {"reject_implausible": False},
        },
        "quick": {
            CollectConfig: _QUICK_COLLECT,
            CpcConfig: _QUICK_CPC,
            InverseConfig: _QUICK_INVERSE,
            GraphConfig: _QUICK_MEMORY,
            ExecuteConfig: _DENSE_PLAN_CONTROL,
            EvaluateConfig: {"n_tasks": 14},
        },
        "paper": {
            CollectConfig: {"n_contexts": 1, "n_trajectories": 1000, "trajectory_length": 50},
            CpcConfig: REAL_FRAMES_ONLY,
            GraphConfig: {"reject_implausible": False},
            EvaluateConfig: {"n_tasks": 14},
        },
    },
)
