"""An evaluation's episodes computed on a Ray cluster (`htm evaluate --executor ray`): each method's tasks
in chunks, one Ray task per chunk, except for a method whose episodes depend on the tasks before them,
which runs its tasks in order in one Ray task. The store must be a folder every node sees at the same
path; the episodes are the ones one process computes."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from artifacts.store import ArtifactInfo, Store
from stages.control.episode import Episode
from stages.core import progress
from stages.core.ray_session import RETRIES, chunks, cluster_cpus, ray_session
from stages.data.tasks import Task
from stages.methods import Method, MethodContext
from stages.settings.specs import Models, PlanningSettings


def run_chunk(
    root: str, models: Models, settings: PlanningSettings, device_name: str, method: Method, tasks: list[Task]
) -> list[Episode]:
    """In a Ray worker: the method's episodes of these tasks, its torch on one thread."""
    import torch

    from stages.core.device import choose_device

    torch.set_num_threads(1)
    context = MethodContext(Store(Path(root)), models, settings, choose_device(device_name))
    return method.run(context, tasks)


def _absolute(models: Models) -> Models:
    """The models with absolute paths, which mean the same in a worker started elsewhere."""
    changes: dict[str, Any] = {}
    for field in dataclasses.fields(models):
        info = getattr(models, field.name)
        if isinstance(info, ArtifactInfo):
            changes[field.name] = dataclasses.replace(info, path=info.path.resolve())
    return dataclasses.replace(models, **changes)


def episodes_on_ray(
    store: Store,
    methods: dict[str, Method],
    tasks: list[Task],
    models: Models,
    settings: PlanningSettings,
    device_name: str,
    address: str | None,
) -> dict[str, list[Episode]]:
    """Every method's episodes of the tasks, in the tasks' order, by method name."""
    with ray_session(address) as ray:
        remote = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=False)(run_chunk)
        root, absolute = str(store.root.resolve()), _absolute(models)
        indices = list(range(len(tasks)))
        pending: dict[Any, tuple[str, list[int]]] = {}
        for name, method in methods.items():
            parts = chunks(indices, cluster_cpus(ray)) if method.independent_tasks else [indices]
            for part in parts:
                chunk = [tasks[i] for i in part]
                pending[remote.remote(root, absolute, settings, device_name, method, chunk)] = (name, part)
        found: dict[str, dict[int, Episode]] = {name: {} for name in methods}
        with progress.bar("evaluate", len(tasks) * len(methods)) as advance:
            while pending:
                (done,), _ = ray.wait(list(pending), num_returns=1)
                name, part = pending.pop(done)
                found[name].update(zip(part, ray.get(done), strict=True))
                advance(len(part))
    return {name: [episodes[i] for i in indices] for name, episodes in found.items()}
