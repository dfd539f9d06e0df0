"""`build-memory`: the memory graph of a dataset with one environment, every frame a node. Stores the frames'
embeddings by the energy model and the graph's sparse edges (the data's own steps, and each frame's
shortcuts); the frames themselves stay in the dataset and are read only for a plan's waypoints."""

from __future__ import annotations

from dataclasses import dataclass

import h5py
import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_images
from artifacts.store import ArtifactInfo, Store
from stages.core import progress
from stages.core.config import GraphConfig
from stages.core.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.data.images import resize
from stages.nets.load import load_connectivity
from stages.planning.build_graph import embed
from stages.planning.memory_edges import SHORTCUTS, MemoryEdges, following_frames, memory_edges
from stages.planning.memory_kinds import frame_kinds, memory_kinds, within_kind

VERSION = 1
FRAME_CHUNK = 2048
"""Frames read, resized and embedded at once."""


@dataclass(frozen=True)
class Memory:
    """A built memory graph in memory."""

    embeddings: np.ndarray
    edges: MemoryEdges
    context: np.ndarray
    """uint8 (h, w, 3): the environment's context image at the model's size."""
    grid: tuple[int, int, int]
    """(contexts, trajectories, steps) of the dataset the frames are numbered in."""

    @classmethod
    def read(cls, info: ArtifactInfo) -> Memory:
        with h5py.File(info.path, "r") as f:
            edges = MemoryEdges(
                following=f["following"][()].astype(np.int64),
                following_log_p=f["following_log_p"][()],
                shortcut_to=f["shortcut_to"][()].astype(np.int64),
                shortcut_log_p=f["shortcut_log_p"][()],
                normaliser=f["normaliser"][()].astype(np.float64),
                candidates=f["candidates"][()].astype(np.int64),
            )
            grid = tuple(int(v) for v in f.attrs["grid"])
            return cls(f["embeddings"][()], edges, f["context"][0], grid)  # type: ignore[arg-type]


def frame_chunks(dataset: ArtifactInfo, size: int) -> tuple[tuple[int, int, int], np.ndarray, list]:
    """The dataset's frame grid, its context image at ``size`` px, and its frames' flat ranges in chunks."""
    with h5py.File(dataset.path, "r") as f:
        grid = tuple(int(v) for v in f["observations"].shape[:3])
        context = resize(f["contexts/images"][0], size)
    total = int(np.prod(grid))
    return grid, context, [range(b, min(b + FRAME_CHUNK, total)) for b in range(0, total, FRAME_CHUNK)]  # type: ignore[return-value]


def read_frames(dataset: ArtifactInfo, flat: np.ndarray, size: int) -> np.ndarray:
    """uint8 (len(flat), size, size, 3): the frames at those flat indices of the dataset's grid."""
    with h5py.File(dataset.path, "r") as f:
        observations = f["observations"]
        grid = observations.shape[:3]
        frames = [observations[np.unravel_index(int(i), grid)] for i in flat]
    return resize(np.stack(frames), size) if frames else np.zeros((0, size, size, 3), np.uint8)


def _read_range(observations: h5py.Dataset, part: range) -> np.ndarray:
    """Frames of a flat range, read trajectory by trajectory (whole chunks, not one frame at a time)."""
    grid = observations.shape[:3]
    steps = grid[2]
    out = []
    first, last = part.start // steps, (part.stop - 1) // steps
    for row in range(first, last + 1):
        c, j = divmod(row, grid[1])
        lo = max(part.start - row * steps, 0)
        hi = min(part.stop - row * steps, steps)
        out.append(observations[c, j, lo:hi])
    return np.concatenate(out)


def memory_spec(dataset: ArtifactInfo, connectivity_info: ArtifactInfo, config: GraphConfig) -> StageSpec:
    """The memory graph's identity: the dataset, the energy model and the shortcut settings."""
    if config.memory_shortcuts not in SHORTCUTS:
        raise HtmError(
            f"unknown --memory-shortcuts {config.memory_shortcuts!r}; choose one of {', '.join(SHORTCUTS)}"
        )
    params = {
        "shortcuts_per_frame": config.memory_k,
        "shortcuts": config.memory_shortcuts,
        "candidates": config.memory_candidates,
    }
    if config.memory_within_kind:
        params["within_kind"] = True
    inputs = {"dataset": dataset, "connectivity": connectivity_info}
    return StageSpec("build-memory", "memory", VERSION, params, inputs, dataset.domain)


def build_memory(
    store: Store,
    dataset: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    config: GraphConfig,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = memory_spec(dataset, connectivity_info, config)
    kinds = memory_kinds(dataset) if config.memory_within_kind else None

    @torch.no_grad()
    def compute(work: Work) -> Writer:
        model = load_connectivity(connectivity_info, device)
        size = int(model.hparams["image_size"])
        grid, context, parts = frame_chunks(dataset, size)
        total = int(np.prod(grid))
        z_parts = []
        with h5py.File(dataset.path, "r") as f, progress.bar("build-memory: embed", total) as advance:
            for part in parts:
                frames = resize(_read_range(f["observations"], part), size)
                z_parts.append(embed(model, frames, context, device))
                advance(len(part))
        z = torch.cat(z_parts).float()
        with progress.bar("build-memory: edges", 2 * total) as advance:
            edges = memory_edges(
                z,
                model.W.detach().float(),
                following_frames(grid),
                config.memory_k,
                config.memory_shortcuts,
                config.memory_candidates,
                0,
                advance,
            )
        if kinds is not None:
            edges = within_kind(edges, frame_kinds(dataset, kinds))
        work.summary = {"frames": total, "edges": int((edges.following >= 0).sum() + edges.shortcut_to.size)}

        def write(f: h5py.File) -> None:
            f.attrs["grid"] = np.array(grid, np.int64)
            write_images(f, "context", context[None])
            write_array(f, "embeddings", z.cpu().numpy())
            write_array(f, "following", edges.following)
            write_array(f, "following_log_p", edges.following_log_p)
            write_array(f, "shortcut_to", edges.shortcut_to.astype(np.int32))
            write_array(f, "shortcut_log_p", edges.shortcut_log_p)
            write_array(f, "normaliser", edges.normaliser)
            write_array(f, "candidates", edges.candidates)

        return write

    return run_stage(store, spec, compute, force=force)
