"""Summaries of executed episodes: means, success per label group and per stratum."""

from __future__ import annotations

import numpy as np

from stages.control.episode import Episode
from stages.data.tasks import Task
from stages.domains.base import SCORE_NAMES


def aggregate(episodes: list[Episode]) -> dict[str, float]:
    """Means over tasks, and the success rate of each group of tasks the domain's labels pick out."""
    summary: dict[str, float] = {
        "tasks": len(episodes),
        "first_plans_feasible": sum(e.first_plan_feasible for e in episodes),
        "success_rate": float(np.mean([e.success for e in episodes])),
    }
    if all(e.success_tight is not None for e in episodes):
        summary["success_rate_tight"] = float(np.mean([bool(e.success_tight) for e in episodes]))
    summary["final_distance"] = float(np.mean([e.final_distance for e in episodes]))
    summary["steps"] = float(np.mean([e.steps for e in episodes]))
    summary["densified_rate"] = float(np.mean([e.densified_at is not None for e in episodes]))
    summary["refined_nodes"] = float(np.mean([e.refined_nodes for e in episodes]))
    summary["turn_steps"] = float(np.mean([e.turn_steps for e in episodes]))
    for group, members in label_groups(episodes).items():
        summary[f"{group}_tasks"] = len(members)
        summary[f"{group}_success_rate"] = (
            float(np.mean([e.success for e in members])) if members else float("nan")
        )
    for name in SCORE_NAMES:
        summary[name] = float(np.nanmean([e.mean_score(name) for e in episodes]))
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in summary.items()}


def label_groups(episodes: list[Episode]) -> dict[str, list[Episode]]:
    """`x` -> the episodes whose bool label x is true; `x_v` -> those whose str label x is v."""
    groups: dict[str, list[Episode]] = {}
    for name in dict.fromkeys(name for e in episodes for name in e.labels):
        values = [e.labels.get(name) for e in episodes]
        if all(isinstance(value, bool) for value in values):
            groups[name] = [e for e, value in zip(episodes, values, strict=True) if value]
        else:
            for level in sorted({str(value) for value in values}):
                groups[f"{name}_{level}"] = [
                    e for e, value in zip(episodes, values, strict=True) if str(value) == level
                ]
    return groups


def per_stratum(tasks: list[Task], episodes: list[Episode]) -> dict[str, dict[str, float]]:
    """Task count and success rate of each stratum among labelled tasks (empty when none is labelled)."""
    groups: dict[str, list[bool]] = {}
    for task, episode in zip(tasks, episodes, strict=True):
        if task.stratum is not None:
            groups.setdefault(task.stratum, []).append(episode.success)
    return {
        name: {"tasks": len(results), "success_rate": round(float(np.mean(results)), 4)}
        for name, results in groups.items()
    }
