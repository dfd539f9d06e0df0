"""The presets `tiny`, `quick` and `paper`: each stage's configuration values, shared and per domain."""

from __future__ import annotations

from typing import Any, TypeVar

from artifacts.errors import HtmError
from stages.core.config import (
    ClassifierConfig,
    CollectConfig,
    CpcConfig,
    CvaeConfig,
    EvaluateConfig,
    ExecuteConfig,
    ForesightConfig,
    HallucinateConfig,
    InverseConfig,
    VideoConfig,
)

PRESETS = ("tiny", "quick", "paper")


TINY_NETWORK: dict[str, Any] = {
    "image_size": 32,
    "channels": (8, 16, 32),
    "epochs": 2,
    "batches_per_epoch": 20,
}
"""What every network of the tiny preset shares: small images, narrow layers, a few updates."""
QUICK_NETWORK: dict[str, Any] = {"image_size": 32, "channels": (32, 64, 128)}
"""The images and widths the quick preset's networks share (the video predictor is narrower)."""


_PRESET_VALUES: dict[str, dict[type, dict[str, Any]]] = {
    "tiny": {
        CollectConfig: {"n_contexts": 6, "n_trajectories": 6, "trajectory_length": 10},
        CvaeConfig: TINY_NETWORK,
        CpcConfig: {
            **TINY_NETWORK,
            "z_dim": 8,
            "contexts_per_batch": 4,
            "anchors_per_context": 8,
            "negatives": 8,
            "hallucinated_negatives": 4,
            "samples_per_context": 8,
        },
        InverseConfig: TINY_NETWORK,
        ClassifierConfig: {**TINY_NETWORK, "z_dim": 8, "batch_size": 32},
        VideoConfig: {**TINY_NETWORK, "batches_per_epoch": 10, "batch_size": 8, "rollout": 5},
        ForesightConfig: {"horizon": 8, "samples": 32, "elites": 4},
        HallucinateConfig: {"n_samples": 40},
        EvaluateConfig: {"n_tasks": 2},
        ExecuteConfig: {"max_steps": 40, "replan_every": 20},
    },
    "quick": {
        CollectConfig: {"n_contexts": 60, "n_trajectories": 20, "trajectory_length": 20},
        CvaeConfig: {**QUICK_NETWORK, "epochs": 8, "batches_per_epoch": 250},
        CpcConfig: {**QUICK_NETWORK, "epochs": 6, "batches_per_epoch": 150},
        InverseConfig: {**QUICK_NETWORK, "epochs": 4, "batches_per_epoch": 200},
        ClassifierConfig: {**QUICK_NETWORK, "epochs": 6, "batches_per_epoch": 150},
        VideoConfig: {"image_size": 32, "channels": (16, 32, 64), "epochs": 6, "batches_per_epoch": 150},
        HallucinateConfig: {"n_samples": 1000},
    },
    "paper": {},
}

C = TypeVar("C")


def preset_config(cls: type[C], preset: str, domain: str | None = None, **overrides: Any) -> C:
    """The preset's configuration of one stage, with every non-None override applied.

    With a domain, the domain's own preset values (its spec's `presets`) replace the shared ones.
    """
    if preset not in PRESETS:
        raise HtmError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
    values = dict(_PRESET_VALUES[preset].get(cls, {}))
    if domain is not None:
        values.update(_domain_preset_values(cls, preset, domain))
    values.update({name: value for name, value in overrides.items() if value is not None})
    return cls(**values)


def _domain_preset_values(cls: type, preset: str, domain: str) -> dict[str, Any]:
    from stages.domains import domain_spec

    try:
        spec = domain_spec(domain)
    except ValueError as exc:
        raise HtmError(str(exc)) from exc
    return dict(spec.presets.get(preset, {}).get(cls, {}))
