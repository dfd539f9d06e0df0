"""`htm evaluate`: planning methods on held-out tasks, reporting success, distance, steps and plan quality."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_json_attr
from artifacts.store import ArtifactInfo, Store
from stages.control.episode import Episode
from stages.control.execute import write_episode, write_media
from stages.control.metrics import aggregate, per_stratum
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import save_gif, save_png, wrapped_strip
from stages.data.tasks import Task, render_task, tasks_digest, tasks_to_json
from stages.domains.pool import DomainPool
from stages.evaluation.intervals import method_summary
from stages.evaluation.plan_map import agent_points, draw_plan_map
from stages.methods import DEFAULT_METHODS, Method, MethodContext, get_method, refuse_unsupported
from stages.settings.specs import Models, PlanningSettings, evaluate_spec

GIF_FRAMES = 80
OPTIONAL_MODELS = ("classifier", "video")


def evaluation_spec(
    tasks: list[Task], models: Models, settings: PlanningSettings, methods: Sequence[Method] | None = None
) -> tuple[StageSpec, dict[str, Method], Models]:
    """The evaluation's identity, its methods by name and the models they use (the optional ones only
    where a method needs them)."""
    chosen = {m.name: m for m in methods} if methods else {n: get_method(n) for n in DEFAULT_METHODS}
    refuse_unsupported(chosen.values(), tasks[0].domain)
    models = _needed_models(models, [need for method in chosen.values() for need in method.needs])
    single = tuple(chosen) == DEFAULT_METHODS
    params = None if single else {name: method.params() for name, method in chosen.items()}
    return evaluate_spec(tasks[0].domain, tasks_digest(tasks), models, settings, params), chosen, models


def evaluate(
    store: Store,
    tasks: list[Task],
    models: Models,
    settings: PlanningSettings,
    device: torch.device,
    force: bool = False,
    methods: Sequence[Method] | None = None,
    ray_address: str | None = None,
    on_ray: bool = False,
) -> StageOutcome:
    """Every method on the same tasks. HTM alone (the default) keeps its artifact layout and cache key.
    With `on_ray`, the episodes are computed on the Ray cluster at `ray_address` (each method's seconds
    are then those of the whole evaluation)."""
    spec, chosen, models = evaluation_spec(tasks, models, settings, methods)
    single = tuple(chosen) == DEFAULT_METHODS
    runs: dict[str, list[Episode]] = {}

    def compute(work: Work) -> Writer:
        seconds = {}
        if on_ray:
            from stages.evaluation.evaluate_ray import episodes_on_ray

            started = time.perf_counter()
            runs.update(episodes_on_ray(store, chosen, tasks, models, settings, device.type, ray_address))
            seconds = dict.fromkeys(chosen, round(time.perf_counter() - started, 3))
        context = MethodContext(store, models, settings, device)
        for name, method in chosen.items():
            if name in runs:
                continue
            started = time.perf_counter()
            runs[name] = method.run(context, tasks)
            seconds[name] = round(time.perf_counter() - started, 3)
        summaries = {name: {**method_summary(eps), "seconds": seconds[name]} for name, eps in runs.items()}
        strata = {name: per_stratum(tasks, eps) for name, eps in runs.items()}
        for name, method_strata in strata.items():
            if method_strata:
                summaries[name]["strata"] = method_strata
        if single:
            work.summary = {
                **aggregate(runs["htm"]),
                **({"strata": strata["htm"]} if strata["htm"] else {}),
                "methods": summaries,
            }
        else:
            work.summary = _multi(summaries)

        def write(f: h5py.File) -> None:
            write_json_attr(f, "tasks", tasks_to_json(tasks))
            if single:
                _write_method(f, tasks[0].domain, runs["htm"])
                return
            write_json_attr(f, "methods", list(runs))
            for name, episodes in runs.items():
                group = f.create_group(f"methods/{name}")
                group.attrs["description"] = chosen[name].description
                _write_method(group, tasks[0].domain, episodes)

        return write

    outcome = run_stage(store, spec, compute, force=force)
    if runs:
        if single:
            write_media(outcome.info, runs["htm"])
        write_comparison_media(outcome.info, tasks, runs)
    return outcome


PER_TASK_ONLY = ("replans", "avoided", "densified")
"""Summary numbers kept in each task's group but not in the results table."""


def _write_table(f: h5py.File | h5py.Group, episodes: list[Episode]) -> None:
    """One column per number of the per-task summaries, the domain's task labels included."""
    table = f.create_group("results")
    summaries = [e.summary() for e in episodes]
    for name in (n for n in summaries[0] if n not in PER_TASK_ONLY):
        values = np.array([s[name] for s in summaries])
        write_array(table, name, values.astype(h5py.string_dtype()) if values.dtype.kind == "U" else values)


def _multi(summaries: dict[str, dict[str, object]]) -> dict[str, object]:
    tasks = next(iter(summaries.values()))["tasks"]
    return {"tasks": tasks, "methods": summaries}


def _needed_models(models: Models, needs: list[str]) -> Models:
    """The models without the optional ones no chosen method needs (they stay out of the cache key)."""
    for role in OPTIONAL_MODELS:
        if role in needs and getattr(models, role) is None:
            raise HtmError(f"a chosen method needs a {role} model; train one with `htm train-{role}`")
    return dataclasses.replace(
        models,
        classifier=models.classifier if "classifier" in needs else None,
        video=models.video if "video" in needs else None,
    )


def _write_method(group: h5py.Group, domain: str, episodes: list[Episode]) -> None:
    _write_table(group, episodes)
    for i, episode in enumerate(episodes):
        task = group.create_group(f"task-{i:03d}")
        write_episode(task, episode, with_frames=False)
        write_array(task, "plan_seconds", np.array(episode.plan_seconds, np.float64))
        for name, points in _map_points(domain, episode).items():
            write_array(task, f"map/{name}", points)


def _map_points(domain: str, episode: Episode) -> dict[str, np.ndarray]:
    """Agent positions for the plan map: graph nodes, the first plan, the executed trajectory."""
    nodes = episode.graph_images if episode.graph_images is not None else np.zeros((0, 1, 1, 3), np.uint8)
    return {
        "nodes": agent_points(domain, nodes),
        "plan": agent_points(domain, episode.plans[0].images),
        "trajectory": agent_points(domain, np.stack(episode.observations)),
    }


@dataclasses.dataclass(frozen=True)
class MediaPaths:
    gif: Path
    plan: Path
    map: Path


def method_media(info: ArtifactInfo, method: str, index: int) -> MediaPaths:
    """Where the pictures of one method's episode on task `index` lie, beside the evaluation."""
    stem = f"{info.path.with_suffix('')}-{method}-{index:03d}"
    return MediaPaths(Path(f"{stem}.gif"), Path(f"{stem}-plan.png"), Path(f"{stem}-map.png"))


def write_comparison_media(info: ArtifactInfo, tasks: list[Task], runs: dict[str, list[Episode]]) -> None:
    """Per method and task: an execution GIF, the first plan as a wrapped strip, and the plan map."""
    with DomainPool() as pool:
        contexts = [render_task(pool.get(t.domain), t)[0] for t in tasks]
    for method, episodes in runs.items():
        for i, episode in enumerate(episodes):
            paths = method_media(info, method, i)
            frames = np.stack(episode.observations)
            keep = np.unique(
                np.linspace(0, len(frames) - 1, min(len(frames), GIF_FRAMES)).round().astype(int)
            )
            save_gif(paths.gif, frames[keep], frame_ms=100)
            save_png(paths.plan, wrapped_strip(episode.plans[0].images))
            points = _map_points(tasks[i].domain, episode)
            save_png(
                paths.map, draw_plan_map(contexts[i], points["nodes"], points["plan"], points["trajectory"])
            )
