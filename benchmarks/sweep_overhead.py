"""What `htm sweep` costs over running the same stages one after another: the grid's stages called in order
in one fresh store (the reference, after one cell run once to warm the process up), then `htm sweep`'s
local executor on other fresh stores, with one worker and with its default pool, as ratios to the
reference measured in the same run.

    python benchmarks/sweep_overhead.py --domains wall --seeds 0,1,2 --preset quick [--methods htm]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from artifacts.store import Store
from stages.evaluation.sweep import Sweep, run_cell
from stages.evaluation.sweep_local import default_workers, run_local
from stages.methods import parse_methods
from stages.training.loop import choose_device


def one_after_another(store: Store, grid: Sweep) -> float:
    """Seconds for every cell's stages called in order in this process."""
    started = time.perf_counter()
    for cell in grid.cells():
        run_cell(store, cell, choose_device("cpu"))
    return time.perf_counter() - started


def swept(store: Store, grid: Sweep, workers: int) -> float:
    started = time.perf_counter()
    run_local(store, grid.cells(), "cpu", workers)
    return time.perf_counter() - started


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--domains", default="wall")
    parser.add_argument("--methods", default="htm")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--tasks", type=int, default=None)
    args = parser.parse_args(argv)
    seeds = tuple(int(s) for s in args.seeds.split(","))
    grid = Sweep(tuple(args.domains.split(",")), parse_methods(args.methods), seeds, args.preset, args.tasks)
    pool = default_workers(len(grid.cells()))
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        run_cell(Store(root / "warm-up"), grid.cells()[0], choose_device("cpu"))  # imports, first renders
        reference = one_after_another(Store(root / "reference"), grid)
        alone = swept(Store(root / "sweep-1"), grid, 1)
        side_by_side = swept(Store(root / "sweep-pool"), grid, pool)
    print(f"cpu cores {os.cpu_count()}, {len(grid.cells())} cells")
    print(f"{'stages one after another':<28} {reference:>9.1f} s  1.000")
    print(f"{'htm sweep --workers 1':<28} {alone:>9.1f} s  {alone / reference:.3f}")
    print(f"{f'htm sweep --workers {pool}':<28} {side_by_side:>9.1f} s  {side_by_side / reference:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
