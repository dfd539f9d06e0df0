"""Maze facts and defaults: PointMaze's ball on a 7 x 7-cell grid, forces in [-1, 1]^2 held for 10 of its
steps (0.1 s, at most 0.75 m of travel), success within 0.45 of the goal, 150 steps per task."""

from __future__ import annotations

from stages.core.config import CollectConfig, CvaeConfig, ExecuteConfig, InverseConfig
from stages.domains.base import DomainSpec
from stages.domains.maze.layout import GRID
from stages.domains.moved_pixels import green_moved

GOAL_RADIUS = 0.45
"""PointMaze's own success rule: the ball's centre within this distance of the goal (its
`compute_terminated` on an episodic task); a test checks that the two agree."""
ACTION_REPEAT = 10
"""PointMaze steps (0.01 s each) per domain step: at its speed limit of 5 m/s the ball moves 0.05 m a step,
half a pixel of a 64-pixel image of the maze, too little for consecutive frames to differ."""
MAX_STEP = 0.75
"""Longest distance the ball travels in one domain step: PointMaze clips each velocity component to 5 m/s
before each of its steps and a full force adds 0.24 m/s within one, so 5.23 m/s per axis for 0.1 s, and
the square root of 2 times that along a diagonal."""

FOREGROUND = {"foreground_weight": 20.0}
"""The ball is a few pixels of the CVAE's 32: unweighted, its decoder learns the bare maze (KL 0, every
hallucination without a ball); weighted 20 times, it places the ball (KL 18.6 nats at the quick preset)."""

QUICK_INVERSE = {"epochs": 20, "history": 1, "max_k": 2}
"""The ball keeps its momentum, which one image does not show: the inverse model also sees the previous
frame, and learns from targets one or two steps ahead, where the action taken decides most of the way."""
QUICK_EXECUTE = {"freeze_steps": 10}
"""A ball pressed into a wall's corner by each replan's same action is a stall after 10 unchanged frames.
With the inverse model above it took seeds 0 / 1 / 2 from 0.80 / 0.75 / 0.75 to 0.90 / 0.95 / 0.90
(docs/experiments/2026-12-21-maze-history-short-targets-frozen-stalls.md)."""

# Replanning every 10 steps rather than 30, with an inverse model trained 20 epochs rather than 4, took seed
# 0's quick run from 0.70 to 0.95 (docs/experiments, 2026-12-18).
SPEC = DomainSpec(
    name="maze",
    action_dim=2,
    action_bound=1.0,
    context_dim=2 + GRID * GRID,
    state_dim=4,
    image_size=64,
    success_threshold=GOAL_RADIUS,
    max_steps=150,
    replan_every=10,
    sensitivity_copies={"ball": green_moved},
    data_revision=1,
    limits_revision=1,
    presets={
        "tiny": {
            CollectConfig: {"n_contexts": 4, "n_trajectories": 4, "trajectory_length": 10},
            CvaeConfig: FOREGROUND,
            InverseConfig: {"history": 1, "max_k": 2},
            ExecuteConfig: {"max_steps": 20, "replan_every": 10, "freeze_steps": 10},
        },
        "quick": {
            CollectConfig: {"n_contexts": 80, "n_trajectories": 20, "trajectory_length": 25},
            CvaeConfig: FOREGROUND,
            InverseConfig: QUICK_INVERSE,
            ExecuteConfig: QUICK_EXECUTE,
        },
        "paper": {CvaeConfig: FOREGROUND},
    },
)
