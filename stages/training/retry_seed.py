"""The seed a network is trained again with when its first training failed its check."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

from stages.core import progress
from stages.core.runner import StageOutcome
from stages.training.training_run import TrainingRun

RETRY_SEED_OFFSET = 1000
"""A network of seed s that failed its check (a flat classifier, a collapsed float32 CVAE) is trained once
more with seed s + this."""
TRY_INSTEAD = "train it longer (--epochs) or with another --seed"


def with_another_seed_if_failed(
    outcome: StageOutcome,
    run: TrainingRun,
    problem: Callable[[dict[str, Any]], str | None],
    train: Callable[[TrainingRun], StageOutcome],
    failure: str,
) -> StageOutcome:
    """`outcome`, or where `problem` finds one in its summary, the network `train` gives for seed
    seed + RETRY_SEED_OFFSET (warned about if it fails too). `failure` names the first one's failure in
    the line logged when it came from the cache (`train-cvae: seed 0's CVAE collapsed`)."""
    found = problem(outcome.info.summary)
    if found is None:
        return outcome
    retry_seed = run.seed + RETRY_SEED_OFFSET
    if outcome.cached:
        progress.log(f"{failure}; the one of seed {retry_seed} stands for it")
    else:
        progress.warn(f"{found}; training it again with seed {retry_seed}")
    outcome = train(replace(run, seed=retry_seed))
    found = problem(outcome.info.summary)
    if found is not None:
        progress.warn(f"{found}; {TRY_INSTEAD}")
    return outcome
