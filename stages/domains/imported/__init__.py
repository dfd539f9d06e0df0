"""Datasets brought in with `htm import`: recorded, not simulated. One environment (graphs over the data's
frames, no CVAE); there is no simulator, so plans are made with `htm plan --frames` and judged against the
data with `htm evaluate-offline`."""

from __future__ import annotations

from typing import Any, NoReturn

import numpy as np

from artifacts.errors import HtmError
from stages.core.config import CpcConfig, GraphConfig, InverseConfig
from stages.domains.base import DomainSpec

NAME = "imported"

_REAL_FRAMES_ONLY: dict[str, Any] = {
    "hallucinated_negatives": 0,
    "plausibility_weight": 0.0,
    "init_from_cvae": False,
}
"""There is no CVAE: the energy model learns from real frames alone."""

_MEMORY: dict[str, Any] = {"reject_implausible": False, "memory": True, "memory_k": 32}
"""Plans over a memory graph of every frame, the data's own steps as edges (as the arm's quick preset)."""

SPEC = DomainSpec(
    name=NAME,
    action_dim=0,
    action_bound=1.0,
    context_dim=0,
    state_dim=0,
    image_size=64,
    success_threshold=float("nan"),
    max_steps=0,
    replan_every=0,
    nodes_from_frames=True,
    presets={
        preset: {
            CpcConfig: _REAL_FRAMES_ONLY | ({"max_k": 10, "epochs": 30} if preset == "quick" else {}),
            InverseConfig: {"encoder": "keypoints"},
            GraphConfig: _MEMORY,
        }
        for preset in ("tiny", "quick", "paper")
    },
)
"""Action width and bound are each dataset's own (its `domain_metadata`); these are placeholders."""


def agent_pixel(image: np.ndarray) -> None:
    return None


def make_domain() -> NoReturn:
    raise HtmError(
        "an imported dataset has no simulator to run: plan with `htm plan --frames DATASET` and judge plans "
        "against the data with `htm evaluate-offline DATASET`"
    )


__all__ = ["NAME", "SPEC", "agent_pixel", "make_domain"]
