"""Obstacle-domain facts and defaults (the paper's): 2.8 x 2.8 table, actions of at most 0.1 per axis,
400 steps, replanning every 80, success within 0.75 of the goal; episodes run on to within 0.25."""

from __future__ import annotations

from stages.core.config import CollectConfig, HallucinateConfig
from stages.domains.base import DomainSpec
from stages.domains.moved_pixels import green_moved

SPEC = DomainSpec(
    name="obstacle",
    action_dim=2,
    action_bound=0.1,
    context_dim=8,
    state_dim=2,
    image_size=64,
    success_threshold=0.75,
    max_steps=400,
    sensitivity_copies={"agent": green_moved},
    replan_every=80,
    tight_threshold=0.25,
    presets={
        "quick": {
            CollectConfig: {"n_contexts": 150, "n_trajectories": 10, "trajectory_length": 20},
            HallucinateConfig: {"n_samples": 2000},
        },
        "paper": {
            CollectConfig: {"n_contexts": 400, "n_trajectories": 30, "trajectory_length": 100},
            HallucinateConfig: {"n_samples": 500},
        },
    },
)
