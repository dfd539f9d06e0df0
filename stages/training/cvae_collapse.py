"""A CVAE whose latent carries almost nothing: how it is recognised, the float32 model trained instead of a
collapsed bfloat16 one, and the seed a collapsed float32 one is trained again with."""

from __future__ import annotations

import dataclasses
from typing import Any

from artifacts.store import ArtifactInfo, Store
from stages.core.config import CvaeConfig
from stages.core.window import Window
from stages.settings.specs import cvae_spec
from stages.training.retry_seed import RETRY_SEED_OFFSET, TRY_INSTEAD

COLLAPSED_KL = 1.0
"""Held-out KL (nats per image, summed over the latent) below which the posterior has collapsed: the
quick presets' healthy models hold 6.5 to 18.7. One collapsed in bfloat16 (0.038: block-wall's seed 1 on an
AMD EPYC with AVX-512 BF16) and held 17.9 when trained in float32, so a collapsed bfloat16 model is trained
again in float32."""
JUDGED_AFTER = 500
"""Updates before a CVAE's latent is judged: the tiny presets' 40 leave every model's KL near 0.04."""


def collapse_problem(summary: dict[str, Any], advice: str | None = TRY_INSTEAD) -> str | None:
    """Why a trained CVAE's samples will all look alike (its latent carries almost nothing) and what to do
    (`advice`; None: the why alone), else None."""
    kl = summary.get("kl")
    if kl is None or kl >= COLLAPSED_KL:
        return None
    why = (
        f"the CVAE's latent carries almost nothing (held-out KL {kl:g} nats, below {COLLAPSED_KL:g}): "
        "its hallucinations would all look alike and plans fail"
    )
    return why if advice is None else f"{why}; {advice}"


def judged_problem(
    config: CvaeConfig, summary: dict[str, Any], advice: str | None = TRY_INSTEAD
) -> str | None:
    """`collapse_problem` for a model trained long enough to judge (`JUDGED_AFTER` updates), else None."""
    if config.epochs * config.batches_per_epoch < JUDGED_AFTER:
        return None
    return collapse_problem(summary, advice)


def float32_retry(config: CvaeConfig, summary: dict[str, Any]) -> CvaeConfig | None:
    """The float32 config that a collapsed bfloat16 model is trained again with (None: the model stands)."""
    if config.precision == "bf16" and judged_problem(config, summary) is not None:
        return dataclasses.replace(config, precision="fp32")
    return None


def standing_cvae(
    store: Store, dataset: ArtifactInfo, config: CvaeConfig, seed: int, window: Window | None
) -> ArtifactInfo | None:
    """The cached CVAE that `train_cvae` returns for a resolved config: its own artifact; for a collapsed
    bfloat16 one the float32 retraining's; for a collapsed float32 one the retraining's of seed
    seed + RETRY_SEED_OFFSET; None while it is still to compute."""
    info = store.find("cvae", cvae_spec(dataset, config, seed, window).key)
    if info is None:
        return None
    retry = float32_retry(config, info.summary)
    if retry is not None:
        config = retry
        info = store.find("cvae", cvae_spec(dataset, config, seed, window).key)
        if info is None:
            return None
    if judged_problem(config, info.summary) is None:
        return info
    return store.find("cvae", cvae_spec(dataset, config, seed + RETRY_SEED_OFFSET, window).key)
