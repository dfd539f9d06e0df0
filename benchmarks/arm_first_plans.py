"""The arm's first plans, without executing them: for each held-out test task, the plan from its start
image to its goal image by today's graph (a random draw of frames) and by memory-graph variants, judged by
the domain's automatic check (`check_plan`, as the evaluation judges first plans) and by the check that
lets an edge stand for up to 10 steps (`check_plan_within`). Prints, per variant, the feasible plans of all
tasks and of the free starts, and writes each variant's plan strips as one
picture (a row a task) under --out.

    python benchmarks/arm_first_plans.py --store DIR [--tasks 14] [--first 0] [--out DIR] [--frames ID]
        [--variant ''] [--variant 'memory=1,memory_shortcuts=forward'] ...

A variant is comma-separated GraphConfig/PlanConfig fields (name=value) over a preset's (--preset quick);
'' is today's graph. The store must hold the arm's dataset and connectivity model (the newest are taken).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from artifacts.store import Store
from stages.core.config import ExecuteConfig, GraphConfig, HallucinateConfig, PlanConfig
from stages.data.images import display_size, resize, save_png, strip
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.domains.arm.domain import is_held
from stages.domains.arm.scores import check_plan, check_plan_within
from stages.planning.memory_planner import memory_planner
from stages.planning.planner import GraphPlanner, make_planner
from stages.planning.task_graph import graph_for_task
from stages.settings.presets import preset_config
from stages.settings.specs import Models, PlanningSettings

CPU = torch.device("cpu")


def parse_variant(text: str) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for item in filter(None, text.split(",")):
        name, value = item.split("=")
        values[name] = float(value) if "." in value else int(value) if value.lstrip("-").isdigit() else value
    return values


def settings_of(variant: dict[str, Any], preset: str = "quick") -> PlanningSettings:
    def config(cls: type) -> Any:
        names = {f.name: f.type for f in dataclasses.fields(cls)}
        own = {k: (bool(v) if names[k] in ("bool", bool) else v) for k, v in variant.items() if k in names}
        return preset_config(cls, preset, "arm", **own)

    return PlanningSettings(
        config(HallucinateConfig), config(GraphConfig), config(PlanConfig), config(ExecuteConfig), 0
    )


def planner_of(store: Store, models: Models, settings: PlanningSettings) -> GraphPlanner:
    if settings.graph.memory:
        return memory_planner(store, models, settings, CPU)[0]
    nodes, graph = graph_for_task(store, models, None, settings, CPU)
    return make_planner(nodes.info, graph.info, models.connectivity, settings.plan, CPU)


@torch.no_grad()
def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--store", type=Path, required=True)
    parser.add_argument("--tasks", type=int, default=14)
    parser.add_argument("--first", type=int, default=0, help="index of the first test task")
    parser.add_argument("--out", type=Path, default=Path("arm-first-plans"))
    parser.add_argument("--variant", action="append", default=None)
    parser.add_argument("--connectivity", help="id or path (default: the newest)")
    parser.add_argument("--frames", help="the dataset planned over (default: the model's own)")
    parser.add_argument("--preset", default="quick", help="the settings variants start from")
    parser.add_argument("--why", action="store_true", help="print what the check finds in each plan")
    args = parser.parse_args(argv)
    store = Store(args.store)
    connectivity = store.resolve(args.connectivity, "connectivity", "arm")
    dataset = (
        store.resolve(args.frames, "dataset", "arm")
        if args.frames
        else store.input_of(connectivity, "dataset")
    )
    if dataset is None:
        raise SystemExit(f"the dataset {connectivity.id} was trained on is not in the store; pass --frames")
    models = Models(None, connectivity, None, dataset)
    domain = make_domain("arm")
    indices = range(args.first, args.first + args.tasks)
    tasks = [held_out_task(domain, "test", i) for i in indices]
    rendered = [render_task(domain, task) for task in tasks]
    free = [not is_held(np.asarray(task.start)) for task in tasks]
    domain.close()
    args.out.mkdir(parents=True, exist_ok=True)
    for text in args.variant or [""]:
        planner = planner_of(store, models, settings_of(parse_variant(text), args.preset))
        feasible, within, rows = [], [], []
        size = planner.graph.images.shape[1]
        for _, start, goal in rendered:
            plan = planner.plan(resize(start, size), resize(goal, size))
            check = check_plan(plan.images)
            feasible.append(check.feasible)
            within.append(check_plan_within(plan.images).feasible)
            if args.why and check.problems:
                index = indices[len(feasible) - 1]
                print(f"  task {index}, {len(plan.nodes)} images: {'; '.join(check.problems)}")
            rows.append(strip(display_size(plan.images[:16], 64)))
        ok, ok_free = sum(feasible), sum(f for f, s in zip(feasible, free, strict=True) if s)
        lengths = [r.shape[1] for r in rows]
        width = max(lengths)
        sheet = np.concatenate([np.pad(r, ((0, 4), (0, width - r.shape[1]), (0, 0))) for r in rows])
        name = text.replace(",", "_").replace("=", "-") or "today"
        save_png(args.out / f"{name}.png", sheet)
        marks = "".join("F" if f else "." for f in feasible)
        line = f"feasible {ok}/{len(tasks)}, free starts {ok_free}/{sum(free)}  {marks}"
        print(f"{text or 'today':60s} {line}  (edges of up to 10 steps: {sum(within)}/{len(tasks)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
