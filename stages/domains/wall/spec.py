"""Block-wall facts and defaults: 1.6 x 1.6 table, actions of at most 0.05 per axis, 500 steps."""

from __future__ import annotations

from stages.domains.base import DomainSpec
from stages.domains.moved_pixels import green_moved

SPEC = DomainSpec(
    name="wall",
    action_dim=2,
    action_bound=0.05,
    context_dim=2,
    state_dim=2,
    image_size=64,
    success_threshold=0.24,
    max_steps=500,
    sensitivity_copies={"agent": green_moved},
    replan_every=200,
)
