"""The per-task loop that every method shares: one simulator per domain, one episode per task, a bar."""

from __future__ import annotations

from collections.abc import Callable

from stages.control.episode import Episode
from stages.core import progress
from stages.data.tasks import Task
from stages.domains.base import Domain
from stages.domains.pool import DomainPool

RunOne = Callable[[Domain, Task], Episode]
"""Runs one task in a simulator of its domain (reset by the task itself) and returns its episode."""


def run_each(tasks: list[Task], label: str, run_one: RunOne) -> list[Episode]:
    """The episodes of `run_one` on every task, in order, with the running success count on the bar."""
    episodes: list[Episode] = []
    with DomainPool() as pool, progress.bar(label, len(tasks)) as advance:
        for task in tasks:
            episodes.append(run_one(pool.get(task.domain), task))
            advance(success=f"{sum(e.success for e in episodes)}/{len(episodes)}")
    return episodes
