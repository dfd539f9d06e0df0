"""`htm plan`: a visual plan from start to goal through the graph of hallucinations of a new context."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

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
from stages.planning.planner import GraphPlanner, make_planner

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
    inputs = {"graph": graph, "nodes": nodes, "connectivity": connectivity_info}
    ends = PlanEnds(start, goal, planner.graph.context)
    return plan_with(store, planner, inputs, as_params(config), ends, force)


@dataclass(frozen=True)
class PlanEnds:
    start: np.ndarray
    goal: np.ndarray
    context: np.ndarray
    """The context image at the planner's size, stored with the plan."""


def plan_with(
    store: Store,
    planner: GraphPlanner,
    inputs: dict[str, ArtifactInfo],
    params: dict[str, Any],
    ends: PlanEnds,
    force: bool = False,
) -> StageOutcome:
    """The `plan` artifact of a planner's path from start to goal (cached by its inputs, parameters and
    the two images), with a PNG strip of it beside it."""
    size = ends.context.shape[0]
    start_small, goal_small = resize(ends.start, size), resize(ends.goal, size)
    domain = next(iter(inputs.values())).domain
    spec = StageSpec(
        "plan",
        "plan",
        VERSION,
        params,
        inputs,
        domain,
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
            write_images(f, "context", ends.context[None])
            f.attrs["threshold"] = plan.threshold
            f.attrs["cost"] = plan.cost

        return write

    outcome = run_stage(store, spec, compute, force=force)
    png = strip_path(outcome.info)
    if force or not png.exists():
        with h5py.File(outcome.info.path, "r") as f:
            save_png(png, strip(display_size(f["images"][()], domain_spec(domain).image_size)))
    return outcome


def write_plan_gif(info: ArtifactInfo) -> Path:
    path = info.path.with_suffix(".gif")
    with h5py.File(info.path, "r") as f:
        save_gif(path, f["images"][()])
    return path
