"""Block-insertion facts and defaults: 0.8 x 0.8 table, 4-D actions in [-0.05, 0.05]^4, 400 steps."""

from __future__ import annotations

import numpy as np

from stages.core.config import CollectConfig, CvaeConfig, ExecuteConfig, InverseConfig
from stages.domains.base import DomainSpec
from stages.domains.insertion.goal_turn import goal_turn
from stages.domains.insertion.scores import blue_mask
from stages.domains.insertion.shapes import MAX_CELLS
from stages.domains.insertion.turned import turned_in_place
from stages.domains.moved_pixels import shifted_far

ACTION_BOUND = 0.05
CONTEXT_DIM = 1 + 2 * MAX_CELLS
"""A shape as a vector: its cell count, then the (x, y) of each cell, zero-padded."""

_OBJECT_DECODER = {"decoder": "object"}
"""The table and the wall are the same in every context and only the agent's shape changes: the CVAE
moves and turns the context's own agent instead of painting one."""

_TURNING_INVERSE = {"max_k": 24, "epochs": 40}
"""A step turns the shape by at most 0.08 rad, which the networks' 32 pixels hardly show: the inverse model
learns to turn from targets up to 24 steps ahead, and needs ten times the shared preset's updates to."""


_TURN_AT_GOAL = {"turn_to": "goal"}
"""A half turn at the goal either way is as good, and the inverse model's torques for it average out: the
controller turns the shape onto the goal's orientation itself, one way, from the two images."""


def _shape_moved(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Frames with the blue shape moved a quarter of the table or more, unturned."""
    return shifted_far(images, blue_mask, rng)


SPEC = DomainSpec(
    name="insertion",
    action_dim=4,
    action_bound=ACTION_BOUND,
    context_dim=CONTEXT_DIM,
    state_dim=3,
    image_size=64,
    success_threshold=0.1,
    max_steps=400,
    replan_every=80,
    data_revision=1,
    agent_colour="blue",
    altered=turned_in_place,
    goal_turn=goal_turn(ACTION_BOUND),
    sensitivity_copies={"turned": turned_in_place, "moved": _shape_moved},
    presets={
        "tiny": {CvaeConfig: _OBJECT_DECODER, ExecuteConfig: _TURN_AT_GOAL},
        "quick": {
            CollectConfig: {"n_contexts": 100, "n_trajectories": 20, "trajectory_length": 25},
            CvaeConfig: _OBJECT_DECODER,
            InverseConfig: _TURNING_INVERSE,
            ExecuteConfig: _TURN_AT_GOAL,
        },
        "paper": {
            CollectConfig: {"n_contexts": 360, "n_trajectories": 20, "trajectory_length": 50},
            CvaeConfig: _OBJECT_DECODER,
            ExecuteConfig: _TURN_AT_GOAL,
        },
    },
)
