"""What `htm sweep` costs over running the same stages one after another: the grid's stages called in order
in one fresh store (the reference, after one cell run once to warm the process up), then `htm sweep`'s
local executor on other fresh stores, with one worker and with its default pool, as ratios to the
reference measured in the same run.

    python benchmarks/sweep_overhead.py --domains wall --seeds 0,1,2 --preset quick [--methods htm]

It also says whether the three runs made the same artifacts (their ids) and each cell's HTM success rate.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from artifacts.store import Store
from stages.core.device import choose_device
from stages.core.precision import resolve as resolve_precision
from stages.methods import parse_methods
from stages.orchestration.registry import run_cell
from stages.orchestration.sweep import Sweep
from stages.orchestration.sweep_local import CellResult, default_workers, run_local

Results = dict[str, CellResult]
"""Per cell label, per stage, the stage's outcome as `htm sweep` reports it (its artifact id among it)."""


def one_after_another(store: Store, grid: Sweep) -> tuple[float, Results]:
    """Seconds for every cell's stages called in order in this process, and their outcomes."""
    started = time.perf_counter()
    results = {}
    for cell in grid.cells():
        outcomes = run_cell(store, cell, choose_device("cpu"))
        results[cell.label] = {stage: outcome.as_json() for stage, outcome in outcomes.items()}
    return time.perf_counter() - started, results


def swept(store: Store, grid: Sweep, workers: int) -> tuple[float, Results]:
    started = time.perf_counter()
    results = run_local(store, grid.cells(), "cpu", workers)
    return time.perf_counter() - started, results


def artifact_ids(results: Results) -> dict[tuple[str, str], str]:
    return {
        (cell, stage): outcome["id"] for cell, stages in results.items() for stage, outcome in stages.items()
    }


def success_rates(results: Results) -> str:
    """Each cell's HTM success rate, from its evaluation stage."""
    rates = []
    for cell, stages in results.items():
        evaluation = next((o for stage, o in stages.items() if stage.startswith("evaluate")), None)
        if evaluation is not None and "success_rate" in evaluation:
            rates.append(f"{cell}: {evaluation['success_rate']:.2f}")
    return ", ".join(rates)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--domains", default="wall")
    parser.add_argument("--methods", default="htm")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--tasks", type=int, default=None)
    parser.add_argument("--precision", default="auto", help="auto, fp32 or bf16, as `htm sweep` takes it")
    args = parser.parse_args(argv)
    seeds = tuple(int(s) for s in args.seeds.split(","))
    precision = resolve_precision(args.precision, "cpu")
    methods = parse_methods(args.methods)
    grid = Sweep(tuple(args.domains.split(",")), methods, seeds, args.preset, args.tasks, precision)
    pool = default_workers(len(grid.cells()))
    with tempfile.TemporaryDirectory() as scratch:
        root = Path(scratch)
        run_cell(Store(root / "warm-up"), grid.cells()[0], choose_device("cpu"))  # imports, first renders
        reference, in_order = one_after_another(Store(root / "reference"), grid)
        alone, by_one = swept(Store(root / "sweep-1"), grid, 1)
        side_by_side, by_pool = swept(Store(root / "sweep-pool"), grid, pool)
    same = artifact_ids(in_order) == artifact_ids(by_one) == artifact_ids(by_pool)
    print(f"cpu cores {os.cpu_count()}, {len(grid.cells())} cells, precision {precision}")
    print(f"{'stages one after another':<28} {reference:>9.1f} s  1.000")
    print(f"{'htm sweep --workers 1':<28} {alone:>9.1f} s  {alone / reference:.3f}")
    print(f"{f'htm sweep --workers {pool}':<28} {side_by_side:>9.1f} s  {side_by_side / reference:.3f}")
    print(f"the same artifact ids in all three: {'yes' if same else 'no'}")
    print(f"HTM success: {success_rates(in_order)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
