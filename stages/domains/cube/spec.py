"""Cube facts and defaults: OGBench's `visual-cube-single-v0`, one environment (graphs over dataset frames,
no CVAE), its 5-D action, its success test (the cube within 4 cm of its goal) and its 200-step episodes."""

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

NQ, NV = 21, 20
"""Sizes of the simulator's qpos and qvel: six arm joints, eight gripper joints, the cube's free joint."""
CUBE_QPOS = 14
"""Where the cube's position (3) and orientation quaternion (4) start in qpos."""
TABLE_LOW = (0.1, -0.6, -0.01)
TABLE_HIGH = (0.8, 0.6, 0.6)
"""Metres: a cube state outside this box has left the table."""
EPISODES_PER_TASK_QUICK = 10
EPISODES_PER_TASK_PAPER = 50
"""OGBench's reference runs judge 50 episodes of each of its five tasks."""
OGBENCH_TASKS = 5
LIFTED_ABOVE = 0.03
"""Metres: a cube whose centre is higher than this (1 cm above resting) is lifted."""


def cube_resting(states: np.ndarray) -> np.ndarray:
    """Per state (..., NQ + NV): 1 where the cube rests on the table, 0 where it is lifted (its kinds of
    frame, which `--positives-within-stratum`, `--memory-within-kind` and `--kind-head` read)."""
    return (np.asarray(states)[..., CUBE_QPOS + 2] <= LIFTED_ABOVE).astype(np.int64)


_QUICK_CPC: dict[str, Any] = {**REAL_FRAMES_ONLY, **ONE_BATCH_OF_FRAMES, "max_k": 3, "epochs": 15}
"""Positives up to 3 steps ahead, one batch of 128 anchors and 256 other frames of the one environment. With
the arm's 10, a free start's plan reached a frame of the cube already lifted by its 4th waypoint (median of
10 tasks) and the gripper closed on nothing by step 8; with 3, by the 11th and step 14
(docs/experiments/2026-12-25-cube-domain.md)."""

_MEMORY: dict[str, Any] = {"reject_implausible": False, "memory": True, "memory_k": 32}
"""Plans over the memory graph of every dataset frame, the data's own steps as edges."""

_QUICK_INVERSE: dict[str, Any] = {"image_size": 64, "encoder": "conv", "max_k": 4, "epochs": 10}
"""At the frames' own 64 pixels, targets 1-4 steps ahead: on 1-step targets of training trajectories its
actions err by 0.17 / 0.15 / 0.15 / 0.23 / 0.18 per component against 0.25 / 0.30 / 0.36 / 0.29 / 0.22 for
the keypoint encoder at 32 pixels, whose errors match the actions' own size
(docs/experiments/2026-12-25-cube-domain.md)."""

_NEAR_WAYPOINTS: dict[str, Any] = {"lookahead": 0, "reach_margin": 3.0}
"""The controller heads for the next waypoint and counts it reached only when the energy model links it
well above the plan's edges, so that it is not sent on to frames of the cube already held."""

_PLANNING: dict[type, dict[str, Any]] = {
    InverseConfig: _QUICK_INVERSE,
    GraphConfig: _MEMORY,
    ExecuteConfig: _NEAR_WAYPOINTS,
}
"""The inverse model, the memory graph and the controller of the quick and paper presets."""

SPEC = DomainSpec(
    name="cube",
    action_dim=5,
    action_bound=1.0,
    context_dim=0,
    state_dim=NQ + NV,
    image_size=64,
    success_threshold=0.04,
    max_steps=200,
    replan_every=50,
    agent_colour="red",
    nodes_from_frames=True,
    anchor_strata=cube_resting,
    data_revision=1,
    presets={
        "tiny": {
            CollectConfig: {"n_contexts": 1, "n_trajectories": 6, "trajectory_length": 10},
            CpcConfig: REAL_FRAMES_ONLY,
            InverseConfig: {"encoder": "keypoints"},
            GraphConfig: {"reject_implausible": False, "memory": True, "memory_k": 4},
        },
        "quick": {
            CollectConfig: {"n_contexts": 1, "n_trajectories": 100, "trajectory_length": 100},
            CpcConfig: _QUICK_CPC,
            **_PLANNING,
            EvaluateConfig: {"n_tasks": OGBENCH_TASKS * EPISODES_PER_TASK_QUICK},
        },
        "paper": {
            CollectConfig: {"n_contexts": 1, "n_trajectories": 1000, "trajectory_length": 100},
            CpcConfig: REAL_FRAMES_ONLY,
            **_PLANNING,
            EvaluateConfig: {"n_tasks": OGBENCH_TASKS * EPISODES_PER_TASK_PAPER},
        },
    },
)
