"""The local executor of `htm sweep`: the grid's cells in a pool of processes on this machine, the cores
divided among them (each process runs its torch on its share)."""

from __future__ import annotations

import multiprocessing
import os
import threading
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from artifacts.store import Store
from stages.core import progress
from stages.orchestration.cell import Cell
from stages.orchestration.registry import run_cell

CellResult = dict[str, dict[str, Any]]
"""Per stage of a cell, its outcome as `StageOutcome.as_json` gives it."""


def default_workers(cells: int) -> int:
    """One process per cell, at most one per core."""
    return max(1, min(cells, os.cpu_count() or 1))


def run_one(root: str, cell: Cell, device_name: str, threads: int) -> CellResult:
    """One cell in this process, its torch on `threads` threads; `device_name` as `--device` takes it
    (`auto` resolved where the cell runs)."""
    import torch

    from stages.core.device import choose_device

    torch.set_num_threads(threads)
    outcomes = run_cell(Store(Path(root)), cell, choose_device(device_name))
    return {stage: outcome.as_json() for stage, outcome in outcomes.items()}


def _exit_with_parent(parent: int) -> None:
    """In a pool process: exit as soon as the sweep that started it is gone (killed), so that no cell
    goes on computing unwatched; its artifacts stay whole, being written atomically."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def run_local(store: Store, cells: list[Cell], device_name: str, workers: int) -> dict[str, CellResult]:
    """Every cell's stages, `workers` cells at a time; results by cell label, in the cells' order. One
    worker runs the cells in this process."""
    results: dict[str, CellResult] = {}
    threads = max(1, (os.cpu_count() or 1) // workers)
    with progress.bar("sweep", len(cells)) as advance:
        if workers == 1:
            for cell in cells:
                advance(0, running=cell.label)
                results[cell.label] = run_one(str(store.root), cell, device_name, threads)
                advance()
        else:
            for cell, result in _in_pool(store, cells, device_name, workers, threads):
                results[cell.label] = result
                progress.log(f"sweep: {cell.label} done")
                advance(left=str(len(cells) - len(results)))
    return {cell.label: results[cell.label] for cell in cells}


def _in_pool(
    store: Store, cells: list[Cell], device_name: str, workers: int, threads: int
) -> Iterator[tuple[Cell, CellResult]]:
    """Each cell with its result, as the pool's processes finish them."""
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        workers, mp_context=context, initializer=_exit_with_parent, initargs=(os.getpid(),)
    )
    with pool:
        running: dict[Future[CellResult], Cell] = {
            pool.submit(run_one, str(store.root), cell, device_name, threads): cell for cell in cells
        }
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in done:
                yield running.pop(future), future.result()
