"""`htm evaluate`: HTM on held-out tasks, reporting success, distance, steps and plan quality."""

from __future__ import annotations

import h5py
import numpy as np
import torch

from artifacts.h5io import write_array, write_json_attr
from artifacts.store import Store
from stages.execute import Episode, aggregate, per_stratum, run_tasks, write_episode, write_media
from stages.runner import StageOutcome, Work, Writer, run_stage
from stages.specs import Models, PlanningSettings, evaluate_spec
from stages.tasks import Task, tasks_digest, tasks_to_json


def evaluate(
    store: Store,
    tasks: list[Task],
    models: Models,
    settings: PlanningSettings,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = evaluate_spec(tasks[0].domain, tasks_digest(tasks), models, settings)

    episodes: list[Episode] = []

    def compute(work: Work) -> Writer:
        episodes.extend(run_tasks(store, tasks, models, settings, device))
        strata = per_stratum(tasks, episodes)
        work.summary = {**aggregate(episodes), **({"strata": strata} if strata else {})}

        def write(f: h5py.File) -> None:
            _write_table(f, episodes)
            write_json_attr(f, "tasks", tasks_to_json(tasks))
            for i, episode in enumerate(episodes):
                write_episode(f.create_group(f"task-{i:03d}"), episode, with_frames=False)

        return write

    outcome = run_stage(store, spec, compute, force=force)
    if episodes:
        write_media(outcome.info, episodes)
    return outcome


PER_TASK_ONLY = ("replans", "avoided")
"""Summary numbers kept in each task's group but not in the results table."""


def _write_table(f: h5py.File, episodes: list[Episode]) -> None:
    """One column per number of the per-task summaries, the domain's task labels included."""
    table = f.create_group("results")
    summaries = [e.summary() for e in episodes]
    for name in (n for n in summaries[0] if n not in PER_TASK_ONLY):
        values = np.array([s[name] for s in summaries])
        write_array(table, name, values.astype(h5py.string_dtype()) if values.dtype.kind == "U" else values)
