"""Means with 95% confidence intervals: over the tasks of one evaluation, and over seeds."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy import stats

if TYPE_CHECKING:
    from stages.control.episode import Episode

Z_95 = float(stats.norm.ppf(0.975))


def mean_interval(
    values: Sequence[float], limits: tuple[float, float] | None = None
) -> tuple[float, float, float]:
    """(mean, low, high): Student's t interval at 95% over the finite values, cut to `limits` (the range the
    values can take, e.g. (0, 1) for rates); the bounds are NaN with fewer than two values, and everything
    is NaN with none."""
    finite = np.asarray([v for v in values if math.isfinite(v)], np.float64)
    if finite.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(finite.mean())
    if finite.size < 2:
        return mean, math.nan, math.nan
    half = float(stats.t.ppf(0.975, finite.size - 1)) * float(finite.std(ddof=1)) / math.sqrt(finite.size)
    low, high = limits if limits is not None else (-math.inf, math.inf)
    return mean, max(low, mean - half), min(high, mean + half)


def proportion_interval(successes: int, trials: int) -> tuple[float, float, float]:
    """(rate, low, high): the Wilson score interval at 95%, which stays inside [0, 1] and is not empty at
    0 or 1 successes out of few trials."""
    if trials == 0:
        return math.nan, math.nan, math.nan
    rate = successes / trials
    z2 = Z_95**2
    centre = (rate + z2 / (2 * trials)) / (1 + z2 / trials)
    half = Z_95 * math.sqrt(rate * (1 - rate) / trials + z2 / (4 * trials**2)) / (1 + z2 / trials)
    return rate, max(0.0, centre - half), min(1.0, centre + half)


def with_interval(name: str, interval: tuple[float, float, float], digits: int = 4) -> dict[str, object]:
    """{name: mean, name_ci95: [low, high]} rounded, NaN bounds as None."""
    mean, low, high = (None if math.isnan(v) else round(v, digits) for v in interval)
    return {name: mean, f"{name}_ci95": [low, high]}


PLAN_SCORES = ("fidelity", "feasibility", "completeness")
UNIT_RANGE = ("success_rate", *PLAN_SCORES)
"""Scores that are fractions, whose intervals stay inside [0, 1]."""


def method_summary(episodes: Sequence[Episode]) -> dict[str, object]:
    """One method's scores over its tasks: each a mean with its 95% interval (success as a proportion)."""
    summary: dict[str, object] = {
        "tasks": len(episodes),
        "first_plans_feasible": sum(e.first_plan_feasible for e in episodes),
    }
    summary |= with_interval(
        "success_rate", proportion_interval(sum(e.success for e in episodes), len(episodes))
    )
    if episodes and all(e.success_tight is not None for e in episodes):
        tight = sum(bool(e.success_tight) for e in episodes)
        summary |= with_interval("success_rate_tight", proportion_interval(tight, len(episodes)))
    summary |= with_interval("final_distance", mean_interval([e.final_distance for e in episodes]))
    summary |= with_interval("steps", mean_interval([float(e.steps) for e in episodes]), 2)
    for name in PLAN_SCORES:
        summary |= with_interval(name, mean_interval([e.mean_score(name) for e in episodes]))
    per_task_plan = [float(np.mean(e.plan_seconds)) if e.plan_seconds else math.nan for e in episodes]
    summary |= with_interval("plan_seconds", mean_interval(per_task_plan))
    summary |= with_interval("prepare_seconds", mean_interval([e.prepare_seconds for e in episodes]))
    summary["plans"] = sum(len(e.plan_seconds) for e in episodes)
    return summary
