"""Where and how a training stage runs, the same for every network it trains."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from artifacts.store import Store
from stages.core.config import NO_BUDGET, MemoryConfig

if TYPE_CHECKING:
    import torch


@dataclass(frozen=True)
class TrainingRun:
    store: Store
    """The store the artifact is written to (and found cached in)."""
    seed: int
    device: torch.device
    force: bool = False
    """Train again even where the store holds the artifact."""
    memory: MemoryConfig = NO_BUDGET
    """How much of the dataset's frames may stand in memory at once."""
