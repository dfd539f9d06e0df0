"""`htm execute`: follow a visual plan in the simulator with the inverse model, replanning as it goes."""

from __future__ import annotations

import dataclasses
import time

import h5py
import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_images, write_json_attr
from artifacts.store import ArtifactInfo, Store
from stages.control.episode import Episode
from stages.control.follower import Densify, run_episode
from stages.control.loop import run_each
from stages.control.metrics import aggregate
from stages.core.runner import StageOutcome, Work, Writer, run_stage
from stages.data.images import display_size, save_png, save_video, strip
from stages.data.tasks import Task, render_task, tasks_digest
from stages.domains import domain_spec
from stages.domains.base import Domain
from stages.nets.load import load_cvae, load_inverse
from stages.planning.frame_pool import FramePool
from stages.planning.memory_planner import MemoryPlanner, memory_planner
from stages.planning.planner import GraphPlanner, Planner, make_planner
from stages.planning.refine import NodeSource, Refiner
from stages.planning.task_graph import graph_for_task, hallucination_images
from stages.settings.specs import Models, PlanningSettings, execute_spec


def run_tasks(
    store: Store, tasks: list[Task], models: Models, settings: PlanningSettings, device: torch.device
) -> list[Episode]:
    """Each task: hallucinate and build its context's graph (cached artifacts), then follow the plan."""
    if models.inverse is None:
        raise HtmError("executing a plan needs an inverse model; pass --inverse")
    inverse = load_inverse(models.inverse, device)
    refines = bool(settings.execute.refine_nodes or settings.execute.task_nodes)
    refining_cvae = load_cvae(models.cvae, device) if refines and models.cvae else None
    pool: FramePool | None = None

    memory: MemoryPlanner | None = None
    if settings.graph.memory:
        started = time.perf_counter()
        memory, _ = memory_planner(store, models, settings, device)
        memory_seconds = time.perf_counter() - started

    def run_one(domain: Domain, task: Task) -> Episode:
        context_image, start_image, _ = render_task(domain, task)
        started = time.perf_counter()
        planner: GraphPlanner
        densify: Densify | None = None
        if memory is not None:
            planner, prepare_seconds = memory, memory_seconds
        else:
            nodes, graph = graph_for_task(
                store, models, context_image, settings, device, start_image=start_image
            )
            planner = make_planner(nodes.info, graph.info, models.connectivity, settings.plan, device)
            prepare_seconds = time.perf_counter() - started
            densify = denser_planner(store, models, context_image, start_image, settings, device)
        nonlocal pool
        refiner: NodeSource | None = None
        if refining_cvae is not None:
            assert models.cvae is not None
            condition, _ = hallucination_images(models.cvae, context_image, start_image)
            refiner = Refiner.of(refining_cvae, condition, settings.execute, settings.seed, device)
        elif refines and models.frames is not None:
            size = planner.graph.images.shape[1]
            pool = pool or FramePool.of(models.frames, size, settings.execute.refine_nodes)
            refiner = pool
        episode = run_episode(domain, task, planner, inverse, settings.execute, device, densify, refiner)
        episode.prepare_seconds, episode.graph_images = prepare_seconds, planner.graph.images
        return episode

    return run_each(tasks, "execute", run_one)


def denser_planner(
    store: Store,
    models: Models,
    context_image: np.ndarray,
    start_image: np.ndarray,
    settings: PlanningSettings,
    device: torch.device,
) -> Densify | None:
    """Builds the planner over densify_factor times as many nodes of the context (None when off)."""
    if not settings.execute.densify_after:
        return None
    count = round(settings.hallucinate.n_samples * settings.execute.densify_factor)
    dense = dataclasses.replace(
        settings, hallucinate=dataclasses.replace(settings.hallucinate, n_samples=count)
    )

    def build() -> Planner:
        nodes, graph = graph_for_task(store, models, context_image, dense, device, start_image=start_image)
        return make_planner(nodes.info, graph.info, models.connectivity, dense.plan, device)

    return build


def write_episode(group: h5py.Group, episode: Episode, with_frames: bool) -> None:
    if with_frames:
        write_images(group, "observations", np.stack(episode.observations))
    write_array(group, "states", np.stack(episode.states))
    write_array(group, "actions", np.stack(episode.actions) if episode.actions else episode.no_actions)
    write_images(group, "plan", episode.plans[0].images)
    for name, value in episode.summary().items():
        group.attrs[name] = value
    write_json_attr(group, "labels", sorted(episode.labels))


def execute(
    store: Store,
    tasks: list[Task],
    models: Models,
    settings: PlanningSettings,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = execute_spec(tasks[0].domain, tasks_digest(tasks), models, settings)
    episodes: list[Episode] = []

    def compute(work: Work) -> Writer:
        episodes.extend(run_tasks(store, tasks, models, settings, device))
        if len(episodes) == 1:
            work.summary = episodes[0].summary()
        else:
            work.summary = {
                "success": [e.success for e in episodes],
                "final_distance": [round(e.final_distance, 4) for e in episodes],
                **aggregate(episodes),
            }

        def write(f: h5py.File) -> None:
            for i, episode in enumerate(episodes):
                write_episode(f.create_group(f"task-{i:03d}"), episode, with_frames=True)

        return write

    outcome = run_stage(store, spec, compute, force=force)
    if episodes:
        write_media(outcome.info, episodes)
    return outcome


def media_paths(info: ArtifactInfo, index: int) -> tuple[str, str]:
    stem = info.path.with_suffix("")
    return f"{stem}-{index:03d}.mp4", f"{stem}-{index:03d}-plan.png"


def write_media(info: ArtifactInfo, episodes: list[Episode]) -> None:
    """A video of each executed trajectory and a strip of its first plan, beside the artifact."""
    from pathlib import Path

    size = domain_spec(info.domain).image_size
    for i, episode in enumerate(episodes):
        video, plan_png = media_paths(info, i)
        save_video(Path(video), np.stack(episode.observations))
        save_png(Path(plan_png), strip(display_size(episode.plans[0].images, size)))
