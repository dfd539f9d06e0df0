"""Planning over a memory graph of N frames: the time per new start and goal, and the peak memory.

A plan embeds two images (the arm's quick-preset energy model, random weights: the same arithmetic), takes
as start and goal the embeddings of two random frames, slightly moved, scores their links to every frame,
joins them to the graph, finds the pruning threshold, runs Dijkstra and reads the plan's frames from an
HDF5 dataset laid out as `collect` writes it (zero frames, so that the file stays small; a frame's read
still decompresses its chunk). The frames' embeddings are random (32-D) in trajectories of 51 steps; the
shortcuts are computed as `build-memory` computes them, over every frame or over `--candidates` of them.
Each N runs in its own process, so its peak resident memory is its own. Reference, in the same run: a plan
of today's dense planner over 1,000 frames (the arm's quick preset).

    python benchmarks/memory_graph.py [--frames 51000 500000] [--candidates 0 8192] [--plans 10]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.h5io import create_images
from stages.core.config import CpcConfig, GraphConfig, PlanConfig
from stages.nets.connectivity import Connectivity
from stages.planning.build_memory import Memory
from stages.planning.memory_edges import following_frames, memory_edges
from stages.planning.memory_planner import MemoryPlanner
from stages.planning.planner import Graph, Planner
from stages.settings.presets import preset_config

CPU = torch.device("cpu")
STEPS = 51
SIZE = 64


def arm_model() -> Connectivity:
    config = preset_config(CpcConfig, "quick", "arm")
    torch.manual_seed(0)
    model = Connectivity(SIZE, config.z_dim, config.channels, config.encoder)
    with torch.no_grad():
        model.W.copy_(torch.eye(config.z_dim) + 0.3 * torch.randn(config.z_dim, config.z_dim))
    return model.eval()


def frame_file(path: Path, n: int) -> h5py.Dataset:
    f = h5py.File(path, "w")
    observations = create_images(f, "observations", (1, n // STEPS, STEPS, SIZE, SIZE, 3))
    block = np.zeros((64, STEPS, SIZE, SIZE, 3), np.uint8)
    for j in range(0, n // STEPS, 64):
        observations[0, j : j + 64] = block[: min(64, n // STEPS - j)]
    return observations


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def one(n: int, candidates: int, plans: int) -> dict[str, float]:
    n = n // STEPS * STEPS
    model, rng = arm_model(), np.random.default_rng(0)
    z = torch.from_numpy(rng.normal(size=(n, 32)).astype(np.float32))
    started = time.perf_counter()
    edges = memory_edges(
        z, model.W.detach(), following_frames((1, n // STEPS, STEPS)), 8, "both-ways", candidates
    )
    build_s = time.perf_counter() - started
    memory = Memory(z.numpy(), edges, np.zeros((SIZE, SIZE, 3), np.uint8), (1, n // STEPS, STEPS))
    with tempfile.TemporaryDirectory() as folder:
        observations = frame_file(Path(folder) / "frames.h5", n)

        def frames(flat: np.ndarray) -> np.ndarray:
            out = np.zeros((len(flat), SIZE, SIZE, 3), np.uint8)
            for m, i in enumerate(flat):
                out[m] = observations[np.unravel_index(int(i), observations.shape[:3])]
            return out

        graph_config = GraphConfig(memory=True, reject_implausible=False)
        planner = MemoryPlanner(memory, frames, model, graph_config, PlanConfig(), CPU)
        images = rng.integers(0, 255, size=(2, SIZE, SIZE, 3), dtype=np.uint8)
        times, lengths = [], []
        for ends in rng.choice(n, size=(plans, 2), replace=False):
            began = time.perf_counter()
            planner.embed(images)
            near = z[torch.from_numpy(ends)] + 0.1 * torch.randn(2, z.shape[1])
            plan = planner.plan_embedded(near, images[0], images[1])
            times.append(time.perf_counter() - began)
            lengths.append(len(plan.nodes))
    return {
        "frames": n,
        "candidates": candidates or n,
        "edges": int(len(planner.sparse.indices)),
        "build_s": round(build_s, 1),
        "plan_s_median": round(float(np.median(times)), 3),
        "plan_s_max": round(float(np.max(times)), 3),
        "plan_nodes_median": float(np.median(lengths)),
        "peak_mb": round(peak_mb()),
    }


def dense_reference(plans: int) -> dict[str, float]:
    model, rng = arm_model(), np.random.default_rng(0)
    z = torch.from_numpy(rng.normal(size=(1000, 32)).astype(np.float32))
    nodes = np.zeros((1000, SIZE, SIZE, 3), np.uint8)
    graph = Graph(nodes, nodes[0], z, model.log_scores(z, z).detach().numpy())
    planner = Planner(graph, model, "density", PlanConfig(), CPU)
    times = []
    for start, goal in rng.integers(0, 255, size=(plans, 2, SIZE, SIZE, 3), dtype=np.uint8):
        began = time.perf_counter()
        with torch.no_grad():
            planner.plan(start, goal)
        times.append(time.perf_counter() - began)
    return {"frames": 1000, "plan_s_median": round(float(np.median(times)), 3), "peak_mb": round(peak_mb())}


@torch.no_grad()
def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, nargs="+", default=[51000, 500000])
    parser.add_argument(
        "--candidates", type=int, nargs="+", default=[0, 8192], help="per --frames; 0: every frame"
    )
    parser.add_argument("--plans", type=int, default=10)
    parser.add_argument("--one", type=int, nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--dense", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(one(args.one[0], args.one[1], args.plans)))
        return 0
    if args.dense:
        print(json.dumps(dense_reference(args.plans)))
        return 0
    script = [sys.executable, __file__, "--plans", str(args.plans)]
    reference = json.loads(
        subprocess.run([*script, "--dense"], check=True, capture_output=True, text=True).stdout
    )
    dense_s, dense_mb = reference["plan_s_median"], reference["peak_mb"]
    print(f"dense planner, 1,000 frames: {dense_s:.3f} s a plan, peak {dense_mb} MB")
    for n, candidates in zip(args.frames, args.candidates + [0] * len(args.frames), strict=False):
        run = subprocess.run(
            [*script, "--one", str(n), str(candidates)], check=True, capture_output=True, text=True
        )
        row = json.loads(run.stdout)
        ratio = row["plan_s_median"] / dense_s
        print(
            f"memory graph, {row['frames']:,} frames ({row['candidates']:,} candidates, "
            f"{row['edges']:,} edges): built in {row['build_s']} s; a plan {row['plan_s_median']:.3f} s "
            f"median, {row['plan_s_max']:.3f} s max ({ratio:.2f} x the dense planner's), "
            f"{row['plan_nodes_median']:.0f} nodes; peak {row['peak_mb']} MB"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
