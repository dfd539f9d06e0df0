"""How far the insertion data turns the shape, and how an evaluation's models see a turn at a task's goal.

    python benchmarks/insertion_turns.py STORE --evaluation ID --task N [--k 8,16,24]

First, from the evaluation's dataset (its recorded simulator states): the yaw change between frames k
steps apart, over every pair of every trajectory. Then, for test task N, the shape is placed at the goal's
position turned by offsets from -pi to pi (poses that leave the table are skipped): for each, the energy
model's log f(o -> goal) and the inverse model's action towards the goal image (its two torques summed,
since they turn the shape as one). A model that sees the turn scores the unturned pose highest and asks
for torques of opposite signs on either side of it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.store import ArtifactInfo, Store
from stages.data.images import resize
from stages.data.tasks import held_out_tasks, render_task
from stages.domains import make_domain
from stages.nets.layers import to_tensor
from stages.nets.load import load_connectivity, load_inverse
from stages.planning.build_graph import embed

CPU = torch.device("cpu")
OFFSETS = np.linspace(-np.pi, np.pi, 17)


def data_turns(dataset: ArtifactInfo, ks: list[int]) -> list[str]:
    with h5py.File(dataset.path, "r") as f:
        yaw = np.unwrap(f["states"][..., 2], axis=-1)
    lines = [
        f"dataset {dataset.id}: {yaw.shape[0]} shapes x {yaw.shape[1]} trajectories x {yaw.shape[2]} frames"
    ]
    for k in ks:
        if k >= yaw.shape[-1]:
            continue
        turn = np.abs(yaw[..., k:] - yaw[..., :-k]).ravel()
        lines.append(
            f"  yaw change over {k:2d} steps: median {np.median(turn):.2f}, 90th percentile "
            f"{np.percentile(turn, 90):.2f}, largest {turn.max():.2f} rad"
        )
    return lines


def required(store: Store, info: ArtifactInfo, role: str) -> ArtifactInfo:
    found = store.input_of(info, role)
    if found is None:
        raise SystemExit(f"{info.id} records no {role} in {store.root}")
    return found


def goal_probe(store: Store, evaluation: ArtifactInfo, task_index: int) -> list[str]:
    connectivity = load_connectivity(required(store, evaluation, "connectivity"), CPU).float()
    inverse = load_inverse(required(store, evaluation, "inverse"), CPU).float()
    task = held_out_tasks("insertion", task_index + 1)[task_index]
    domain = make_domain("insertion")
    context, _, goal = render_task(domain, task)
    cells = len(domain.context_to_json(task.context)["cells"])
    offsets, images = [], []
    for offset in OFFSETS:
        pose = task.goal.copy()
        pose[2] += offset
        try:
            domain.reset(task.context, pose)
        except ValueError:
            continue
        offsets.append(offset)
        images.append(domain.render())
    domain.close()
    cpc_size, inverse_size = int(connectivity.hparams["image_size"]), int(inverse.hparams["image_size"])
    batch = np.stack(images)
    with torch.no_grad():
        z = embed(connectivity, resize(batch, cpc_size), resize(context, cpc_size), CPU)
        z_goal = embed(connectivity, resize(goal[None], cpc_size), resize(context, cpc_size), CPU)
        log_f = connectivity.log_scores(z, z_goal)[:, 0].numpy()
        n = len(batch)
        actions = inverse(
            to_tensor(resize(batch, inverse_size), CPU),
            to_tensor(resize(goal[None], inverse_size), CPU).expand(n, -1, -1, -1),
            to_tensor(resize(context[None], inverse_size), CPU).expand(n, -1, -1, -1),
        ).numpy()
    lines = [
        f"task {task_index} ({cells} cells), goal pose {[round(float(v), 2) for v in task.goal]}",
        "| yaw offset (rad) | log f(o -> goal) | torque sum asked |",
        "| --- | --- | --- |",
    ]
    for offset, score, action in zip(offsets, log_f, actions, strict=True):
        lines.append(f"| {offset:+.2f} | {score:.2f} | {action[2] + action[3]:+.3f} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("store", type=Path)
    parser.add_argument("--evaluation", required=True, help="id or path of an insertion evaluation")
    parser.add_argument("--task", type=int, required=True, help="index into the insertion test split")
    parser.add_argument("--k", default="8,16,24", help="comma-separated steps apart")
    args = parser.parse_args()

    store = Store(args.store)
    evaluation = store.resolve(args.evaluation, "evaluation", "insertion")
    dataset = required(store, required(store, evaluation, "inverse"), "dataset")
    print("\n".join(data_turns(dataset, [int(k) for k in args.k.split(",")])))
    print("\n".join(goal_probe(store, evaluation, args.task)))


if __name__ == "__main__":
    main()
