"""`htm sweep` on a Ray cluster of two nodes started on this machine (`ray.cluster_utils.Cluster`, one CPU
each), against the local executor's pool on another fresh store, in the same run: both times, their ratio,
and whether every artifact id agrees.

    python benchmarks/sweep_two_nodes.py --domains wall,arm --methods htm,inverse --seeds 0,1 --preset tiny
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from contextlib import redirect_stdout
from pathlib import Path

from artifacts.store import Store
from stages.methods import parse_methods
from stages.orchestration.sweep import Sweep
from stages.orchestration.sweep_local import CellResult, run_local
from stages.orchestration.sweep_ray import run_ray


def ids(results: dict[str, CellResult]) -> dict[str, dict[str, str]]:
    return {cell: {stage: o["id"] for stage, o in stages.items()} for cell, stages in results.items()}


def on_two_nodes(store: Store, grid: Sweep) -> tuple[float, dict[str, CellResult]]:
    from ray.cluster_utils import Cluster

    with redirect_stdout(sys.stderr):
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1})
        cluster.add_node(num_cpus=1)
    try:
        started = time.perf_counter()
        results = run_ray(store, grid.cells(), "cpu", cluster.address, cpus=1, gpus=0)
        return time.perf_counter() - started, results
    finally:
        cluster.shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--domains", default="wall,arm")
    parser.add_argument("--methods", default="htm,inverse")
    parser.add_argument("--seeds", default="0,1")
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--tasks", type=int, default=1)
    args = parser.parse_args(argv)
    seeds = tuple(int(s) for s in args.seeds.split(","))
    grid = Sweep(tuple(args.domains.split(",")), parse_methods(args.methods), seeds, args.preset, args.tasks)
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        started = time.perf_counter()
        local = run_local(Store(root / "local"), grid.cells(), "cpu", 2)
        local_s = time.perf_counter() - started
        ray_s, on_ray = on_two_nodes(Store(root / "ray"), grid)
    same = ids(local) == ids(on_ray)
    print(f"cpu cores {os.cpu_count()}, {len(grid.cells())} cells, preset {args.preset}")
    print(f"{'htm sweep --workers 2':<36} {local_s:>8.1f} s  1.000")
    print(f"{'two-node Ray cluster (1 CPU each)':<36} {ray_s:>8.1f} s  {ray_s / local_s:.3f}")
    print(f"same artifact ids: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
