"""`htm plan`: a visual plan from start to goal through the graph of hallucinations of a new context."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.h5io import write_array, write_images
from artifacts.keys import array_digest
from artifacts.store import ArtifactInfo, Store
from stages.core.config import PlanConfig
from stages.core.params import as_params
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import display_size, resize, save_gif, save_png, strip
from stages.domains import domain_spec
from stages.planning.planner import make_planner

VERSION = 1


def strip_path(info: ArtifactInfo) -> Path:
    return info.path.with_suffix(".png")


def plan_stage(
    store: Store,
    nodes: ArtifactInfo,
    graph: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    start: np.ndarray,
    goal: np.ndarray,
    config: PlanConfig,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    planner = make_planner(nodes, graph, connectivity_info, config, device)
    size = planner.graph.images.shape[1]
    start_small, goal_small = resize(start, size), resize(goal, size)
    spec = StageSpec(
        "plan",
        "plan",
        VERSION,
        as_params(config),
        {"graph": graph, "nodes": nodes, "connectivity": connectivity_info},
        graph.domain,
        extra_keys={"start": array_digest(start_small), "goal": array_digest(goal_small)},
    )

    def compute(work: Work) -> Writer:
        plan = planner.plan(start_small, goal_small)
        work.summary = {
            "length": len(plan.nodes),
            "cost": round(plan.cost, 4),
            "threshold": round(plan.threshold, 4),
        }

        def write(f: h5py.File) -> None:
            write_images(f, "images", plan.images)
            write_array(f, "nodes", np.array(plan.nodes))
            write_images(f, "context", planner.graph.context[None])
            f.attrs["threshold"] = plan.threshold
            f.attrs["cost"] = plan.cost

        return write

    outcome = run_stage(store, spec, compute, force=force)
    png = strip_path(outcome.info)
    if force or not png.exists():
        with h5py.File(outcome.info.path, "r") as f:
            save_png(png, strip(display_size(f["images"][()], domain_spec(graph.domain).image_size)))
    return outcome


def write_plan_gif(info: ArtifactInfo) -> Path:
    path = info.path.with_suffix(".gif")
    with h5py.File(info.path, "r") as f:
        save_gif(path, f["images"][()])
    return path
