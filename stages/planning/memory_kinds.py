"""Shortcuts that never join frames of different kinds (the arm: block lying free, block held), as the
dataset's states tell them apart: a change of kind, such as a grasp, then enters a plan only on the data's
own steps, where it happened."""

from __future__ import annotations

import dataclasses

import h5py
import numpy as np

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.domains import domain_spec
from stages.planning.memory_edges import MemoryEdges


def frame_kinds(dataset: ArtifactInfo) -> np.ndarray:
    """int (n,): each frame's kind in the memory's flat order, by the domain's strata of states."""
    strata = domain_spec(dataset.domain).anchor_strata
    if strata is None:
        raise HtmError(f"the {dataset.domain} domain has no kinds of frame; leave out --memory-within-kind")
    with h5py.File(dataset.path, "r") as f:
        return np.asarray(strata(f["states"][()])).reshape(-1)


def within_kind(edges: MemoryEdges, kinds: np.ndarray) -> MemoryEdges:
    """The edges with every shortcut between frames of different ``kinds`` dropped (its log p -inf, as a
    shortcut the search never takes); the data's own steps stay."""
    across = kinds[edges.shortcut_to] != kinds[:, None]
    log_p = np.where(across, -np.inf, edges.shortcut_log_p).astype(edges.shortcut_log_p.dtype)
    return dataclasses.replace(edges, shortcut_log_p=log_p)
