"""Configs as cache-key parameters and back."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

C = TypeVar("C")


KEYLESS: dict[str, Any] = {
    "precision": "fp32",
    "decoder": "paint",
    "condition": "context",
    "action_bins": 0,
    "altered_negatives": 0,
    "balanced_anchors": False,
    "encoder": "conv",
    "keypoints": 32,
    "keypoint_channels": [16, 32, 32],
    "foreground_weight": 1.0,
    "refine_nodes": 0,
    "refine_spread": 0.5,
    "refine_draws": 0,
    "task_nodes": 0,
    "hold_way": False,
    "turn_to": "off",
    "history": 0,
    "reencode": "pixels",
    "freeze_steps": 0,
    "edge_power": 1.0,
    "memory": False,
    "memory_k": 8,
    "memory_shortcuts": "both-ways",
    "memory_candidates": 0,
    "join_k": 32,
}
"""Settings left out of cache keys at these values (see `as_params`)."""


def as_params(config: Any) -> dict[str, Any]:
    """A config as cache-key parameters, without the settings at their `KEYLESS` values (a `precision` of
    fp32, a CVAE `decoder` of `paint`, an inverse model's `action_bins` of 0): those are what the stages did
    before they were settings, so their keys (and a store made then) stay valid."""
    params = {name: list(v) if isinstance(v, tuple) else v for name, v in dataclasses.asdict(config).items()}
    return {name: v for name, v in params.items() if name not in KEYLESS or KEYLESS[name] != v}


def from_params(cls: type[C], params: dict[str, Any]) -> C:
    names = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in params.items() if k in names}
    return cls(**values)
