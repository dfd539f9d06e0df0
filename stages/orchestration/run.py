"""`htm run`: every stage of one domain and seed in the registry's order, each reusing its cached artifact."""

from __future__ import annotations

from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.runner import StageOutcome
from stages.orchestration.cell import Cell
from stages.orchestration.registry import cell_status, run_cell

if TYPE_CHECKING:
    import torch


def cached_run(store: Store, cell: Cell) -> dict[str, StageOutcome] | None:
    """Every stage's artifact when all of them exist already (no network is loaded), else None."""
    status = cell_status(store, cell)
    if any(info is None for info in status.values()):
        return None
    return {
        name: StageOutcome(info, cached=True, resumed=False, seconds=0.0)
        for name, info in status.items()
        if info
    }


def run_pipeline(
    store: Store, cell: Cell, device: torch.device, force: bool = False
) -> dict[str, StageOutcome]:
    """`htm run`: every stage of the cell in order, each reusing its cached artifact unless forced."""
    return run_cell(store, cell, device, force)
