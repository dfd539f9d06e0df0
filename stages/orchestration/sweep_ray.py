"""The Ray executor of `htm sweep`: each cell is a Ray task asking for the CPUs and GPUs it needs, retried
when its worker dies (a retried cell finds its finished stages cached and resumes its training from the
last epoch). The store must be a folder every node sees at the same path, and htm installed on every
node; `pip install "htm[cluster]"` brings Ray."""

from __future__ import annotations

from typing import Any

from artifacts.store import Store
from stages.core import progress
from stages.core.ray_session import RETRIES, ray_session
from stages.orchestration.cell import Cell
from stages.orchestration.sweep_local import CellResult, run_one


def run_ray(
    store: Store, cells: list[Cell], device_name: str, address: str | None, cpus: int, gpus: float
) -> dict[str, CellResult]:
    """Every cell as a Ray task on the cluster at `address` (else `RAY_ADDRESS`, else a Ray instance
    started on this machine for the sweep); results by cell label, in the cells' order."""
    with ray_session(address) as ray:
        return _run_tasks(ray, store, cells, device_name, cpus, gpus)


def _run_tasks(
    ray: Any, store: Store, cells: list[Cell], device_name: str, cpus: int, gpus: float
) -> dict[str, CellResult]:
    task = ray.remote(num_cpus=cpus, num_gpus=gpus, max_retries=RETRIES, retry_exceptions=False)(run_one)
    pending = {task.remote(str(store.root.resolve()), cell, device_name, cpus): cell for cell in cells}
    results: dict[str, CellResult] = {}
    with progress.bar("sweep", len(cells)) as advance:
        while pending:
            (done,), _ = ray.wait(list(pending), num_returns=1)
            cell = pending.pop(done)
            results[cell.label] = ray.get(done)
            progress.log(f"sweep: {cell.label} done")
            advance(running=str(len(pending)))
    return {cell.label: results[cell.label] for cell in cells}
