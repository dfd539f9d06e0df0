"""Block-wall facts and defaults: 1.6 x 1.6 table, actions of at most 0.05 per axis, 500 steps."""

from __future__ import annotations

from typing import Any

from stages.core.config import CvaeConfig
from stages.domains.base import DomainSpec
from stages.domains.moved_pixels import green_moved

FOREGROUND: dict[str, Any] = {"foreground_weight": 4.0}
"""The block is a few pixels of the CVAE's 32. Unweighted, the seed-1 quick CVAE learned the bare table in
bfloat16 on an AMD EPYC (held-out KL 0.038 nats, every hallucination alike; 17.9 in float32); weighted 4
times it places the block in bfloat16 too (KL 20.3)."""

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
    presets={"quick": {CvaeConfig: FOREGROUND}, "paper": {CvaeConfig: FOREGROUND}},
)
