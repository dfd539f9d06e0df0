"""Where the first edge of a free-start arm plan goes, and where it could go.

For each free-start task of an arm evaluation over dataset frames: how many graph nodes show the block held
within the grasp radius of where the task's block lies (the nodes a feasible first edge can reach), the rank
of the best of them among the start's successors by the energy model's score, and the simulator state of
the frame the first plan goes to first. The nodes are drawn again as the evaluation drew them.

    python benchmarks/arm_first_edges.py EVALUATION.h5
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.store import read_info
from stages.data.images import resize
from stages.data.tasks import held_out_tasks
from stages.domains import make_domain
from stages.domains.arm.spec import GRASP_RADIUS, holds_block
from stages.nets.load import load_connectivity
from stages.planning.build_graph import embed
from stages.planning.frame_nodes import draw_frames


def input_path(attrs: h5py.AttributeManager, role: str) -> Path:
    return Path(json.loads(attrs["inputs"])[role]["path"])


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("evaluation", type=Path)
    args = parser.parse_args()
    device = torch.device("cpu")
    with h5py.File(args.evaluation, "r") as f:
        connectivity = read_info(input_path(f.attrs, "connectivity"))
        dataset = read_info(input_path(f.attrs, "frames"))
        params = json.loads(f.attrs["params"])
        plans = {name: f[name]["plan"][()] for name in f if name.startswith("task-")}
    size = int(connectivity.params["image_size"])
    frames_drawn, flat, context = draw_frames(dataset, params["hallucinate"]["n_samples"], params["seed"])
    images, context = resize(frames_drawn, size), resize(context[None], size)[0]
    with h5py.File(dataset.path, "r") as f:
        states = f["states"][()].reshape(-1, 4)[flat]
    is_held = holds_block(states)
    model = load_connectivity(connectivity, device).eval()
    node_z = embed(model, images, context, device).float()
    domain = make_domain("arm")
    tasks = held_out_tasks("arm", len(plans))
    print("| task | nodes within reach | best one's rank | first waypoint: held | block moved (m) |")
    print("| --- | --- | --- | --- | --- |")
    for index, task in enumerate(tasks):
        if index % 2:
            continue
        domain.reset(task.context, task.start)
        start_z = embed(model, resize(domain.render()[None], size), context, device).float()
        with torch.no_grad():
            scores = model.log_scores(start_z, node_z).float().numpy()[0]
        block = task.start[2:]
        reachable = is_held & (np.linalg.norm(states[:, 2:] - block, axis=1) < GRASP_RADIUS)
        ranks = np.flatnonzero(reachable[np.argsort(-scores)])
        best = str(ranks[0] + 1) if len(ranks) else "-"
        plan = plans[f"task-{index:03d}"].astype(int)
        first = int(np.abs(images.astype(int) - plan[1]).reshape(len(images), -1).sum(1).argmin())
        moved = np.linalg.norm(states[first, 2:] - block)
        print(f"| {index} | {reachable.sum()} | {best} | {'yes' if is_held[first] else 'no'} | {moved:.2f} |")


if __name__ == "__main__":
    main()
