"""Plan the arm's 14 test tasks over dataset frames with one energy model, without executing them, and say
which first plans are feasible; also how the model scores steps across the wall against steps beside it.

A quick look at a connectivity model (seconds, against minutes for `htm evaluate`):

    python tools/arm_plan_check.py STORE [--connectivity ID] [--count 1000] [--tasks 14] [--strips DIR]

The frames are drawn from the model's training dataset as `htm evaluate` draws them (seed 0). For the
wall figures, pairs of held-block frames whose hands lie at x < 0.1 (in front of the wall) are grouped by
the hands' distance; each line
gives the mean normalised log p(i -> j) of the pairs on opposite sides of the wall and of those on the same
side. A model that knows the wall scores the first far below the second.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.store import ArtifactInfo, Store
from stages.core.config import PlanConfig
from stages.data.images import display_size, resize, save_png, strip
from stages.data.tasks import held_out_tasks, render_task
from stages.domains.arm import geometry
from stages.domains.arm.domain import ArmDomain, is_held
from stages.domains.arm.scores import check_plan
from stages.nets.connectivity import Connectivity
from stages.nets.load import load_connectivity
from stages.planning.build_graph import embed
from stages.planning.frame_nodes import draw_frames
from stages.planning.planner import Graph, Planner
from stages.planning.search import normalised_log_scores

CPU = torch.device("cpu")
DISTANCE_BANDS = ((0.08, 0.12), (0.12, 0.16), (0.16, 0.20))


def wall_lines(log_p: np.ndarray, states: np.ndarray) -> list[str]:
    held = np.nonzero([is_held(state) for state in states])[0]
    hands = states[held, :2]
    distance = np.hypot(*(hands[:, None] - hands[None]).transpose(2, 0, 1))
    side = np.array([geometry.wall_side(hand) for hand in hands])
    in_front = (hands[:, 0] < 0.1)[:, None] & (hands[:, 0] < 0.1)[None]
    across = (side[:, None] != side[None]) & in_front
    beside = (side[:, None] == side[None]) & in_front
    pairs = log_p[np.ix_(held, held)]
    lines = []
    for low, high in DISTANCE_BANDS:
        band = (distance >= low) & (distance < high)
        a, b = pairs[band & across], pairs[band & beside]
        lines.append(
            f"hands {low:.2f}-{high:.2f} m apart: across the wall {_mean(a)} ({a.size} pairs), "
            f"same side {_mean(b)} ({b.size} pairs)"
        )
    return lines


def _mean(values: np.ndarray) -> str:
    return f"{values.mean():.2f}" if values.size else "-"


def frame_graph(
    store: Store, info: ArtifactInfo, model: Connectivity, count: int
) -> tuple[Graph, np.ndarray]:
    """The graph over `count` frames of the model's own dataset, and the frames' simulator states."""
    size = int(info.params["image_size"])
    dataset = store.input_of(info, "dataset")
    if dataset is None:
        raise SystemExit(f"the dataset that {info.id} was trained on is not in {store.root}")
    images, flat, context = draw_frames(dataset, count, 0)
    with h5py.File(dataset.path, "r") as f:
        states = f["states"][()].reshape(-1, 4)[flat]
    nodes, context = resize(images, size), resize(context, size)
    with torch.no_grad():
        z = embed(model, nodes, context, CPU)
        log_scores = model.log_scores(z, z).double().numpy()
    return Graph(nodes, context, z, log_scores), states


def first_plans(planner: Planner, size: int, tasks: int, strips: Path | None) -> int:
    """Plans the first `tasks` test tasks, prints one line each, and returns how many are feasible."""
    domain = ArmDomain()
    feasible = 0
    for index, task in enumerate(held_out_tasks("arm", tasks)):
        _, start, goal = render_task(domain, task)
        plan = planner.plan(resize(start, size), resize(goal, size))
        check = check_plan(plan.images)
        feasible += check.feasible
        start_kind = "held" if is_held(task.start) else "free"
        fault = check.problems[0] if check.problems else ""
        print(f"task {index:2d} {start_kind} {len(plan.nodes):2d} images feasible={check.feasible} {fault}")
        if strips is not None:
            save_png(strips / f"plan-{index:03d}.png", strip(display_size(plan.images, 64)))
    domain.close()
    return feasible


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path)
    parser.add_argument("--connectivity", help="id or path (default: the newest)")
    parser.add_argument("--count", type=int, default=1000, help="dataset frames as nodes")
    parser.add_argument("--tasks", type=int, default=14, help="test tasks planned (default: all 14)")
    parser.add_argument("--strips", type=Path, help="write each first plan's strip here")
    args = parser.parse_args(argv)

    store = Store(args.store)
    info = store.resolve(args.connectivity, "connectivity", "arm")
    size = int(info.params["image_size"])
    model = load_connectivity(info, CPU)
    graph, states = frame_graph(store, info, model, args.count)
    print(f"{info.id} ({size} px), {args.count} frames as nodes")
    print("\n".join(wall_lines(normalised_log_scores(graph.log_scores), states)))
    planner = Planner(graph, model, "density", PlanConfig(), CPU)
    feasible = first_plans(planner, size, args.tasks, args.strips)
    print(f"feasible first plans: {feasible}/{args.tasks}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
