"""A connectivity classifier that scores every pair alike: how it is recognised, and the seed it is
trained again with."""

from __future__ import annotations

from typing import Any

from stages.core.config import ClassifierConfig

FLAT_ACCURACY = 0.6
"""Held-out accuracy (half the pairs are positives) below which the classifier tells nothing apart. The
quick preset's insertion classifiers reached 0.86 and 0.93 on seeds 0 and 2. Seed 1's stayed at the loss
of chance (0.693) after a spike in its third epoch and held 0.543; the same data under seed 1001 gave
0.928."""
JUDGED_AFTER = 500
"""Updates before a classifier is judged (the tiny preset's 20 have not left chance)."""


def flat_problem(config: ClassifierConfig, summary: dict[str, Any]) -> str | None:
    """Why a classifier trained long enough to judge scores every pair alike, else None."""
    accuracy = summary.get("accuracy")
    if config.epochs * config.batches_per_epoch < JUDGED_AFTER or accuracy is None:
        return None
    if accuracy >= FLAT_ACCURACY:
        return None
    return (
        f"the classifier tells close pairs from far ones no better than chance (held-out accuracy "
        f"{accuracy:g}, below {FLAT_ACCURACY:g}): SPTM's plans would be the start and the goal alone"
    )
