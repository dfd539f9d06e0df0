"""Shortcuts that never join frames of different kinds (the arm: block lying free, block held), as the
dataset's states tell them apart: a change of kind, such as a grasp, then enters a plan only on the data's
own steps, where it happened."""

from __future__ import annotations

import dataclasses

import h5py
import numpy as np

from artifacts.store import ArtifactInfo
from stages.domains import kinds_of_frame
from stages.domains.base import Strata
from stages.planning.memory_edges import MemoryEdges


def memory_kinds(dataset: ArtifactInfo) -> Strata:
    """The dataset's domain's kinds of frame, which `--memory-within-kind` needs."""
    return kinds_of_frame(dataset.domain, "--memory-within-kind")


def frame_kinds(dataset: ArtifactInfo, kinds: Strata) -> np.ndarray:
    """int (n,): each frame's kind in the memory's flat order, read off the dataset's states."""
    with h5py.File(dataset.path, "r") as f:
        return np.asarray(kinds(f["states"][()])).reshape(-1)


def within_kind(edges: MemoryEdges, kinds: np.ndarray) -> MemoryEdges:
    """The edges with every shortcut between frames of different ``kinds`` dropped (its log p -inf, as a
    shortcut the search never takes); the data's own steps stay."""
    across = kinds[edges.shortcut_to] != kinds[:, None]
    log_p = np.where(across, -np.inf, edges.shortcut_log_p).astype(edges.shortcut_log_p.dtype)
    return dataclasses.replace(edges, shortcut_log_p=log_p)
