"""Arm facts and defaults: one environment, hand moves of 3 cm per unit action, 300 steps per task."""

from __future__ import annotations

from stages.domains.base import DomainSpec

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
)
