"""`htm export`: a dataset artifact written in another format, each trajectory one episode, with htm's
sidecar (domain, contexts) beside it so that `htm import` rebuilds the same dataset."""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from artifacts.errors import HtmError
from artifacts.h5io import read_json_attr
from artifacts.store import ArtifactInfo
from stages.core import progress
from stages.interchange.episodes import Contexts, Episode, Recording
from stages.interchange.formats import format_module
from stages.interchange.sidecar import write_sidecar


def dataset_recording(info: ArtifactInfo) -> Recording:
    """The dataset as episodes: each trajectory one, or, for an import, the source's episodes again (the
    trajectories cut from each joined up, the held-out ones after them in their places)."""
    with h5py.File(info.path, "r") as f:
        n_contexts, n_trajectories, frames = f["observations"].shape[:3]
        contexts = Contexts(f["contexts/images"][()], f["contexts/params"][()].astype(np.float32))
        metadata = read_json_attr(f, "domain_metadata") or {}
        imported = "trajectories" in f
    if imported:
        return _source_episodes(info, contexts, metadata)
    total = n_contexts * n_trajectories

    def episodes() -> Iterator[Episode]:
        with h5py.File(info.path, "r") as f, progress.bar("export: episodes", total) as advance:
            for c in range(n_contexts):
                observations, actions, states = (f[name][c] for name in ("observations", "actions", "states"))
                for j in range(n_trajectories):
                    yield Episode(
                        observations[j], actions[j].astype(np.float32), states[j].astype(np.float32), c
                    )
                    advance()

    owners = [c for c in range(n_contexts) for _ in range(n_trajectories)]
    return Recording([frames] * total, episodes, contexts, info.domain, metadata, owners)


def _pieces(f: h5py.File) -> dict[int, list[tuple[int, int, int]]]:
    """Per source episode, the (context, trajectory, first step) of each trajectory cut from it."""
    pieces: dict[int, list[tuple[int, int, int]]] = {}
    episode, first = f["trajectories/episode"][()], f["trajectories/first_step"][()]
    for (c, j), e in np.ndenumerate(episode):
        pieces.setdefault(int(e), []).append((c, j, int(first[c, j])))
    return pieces


def _source_episodes(info: ArtifactInfo, contexts: Contexts, metadata: dict) -> Recording:
    with h5py.File(info.path, "r") as f:
        pieces, steps = _pieces(f), f["actions"].shape[2]
        held = {int(e): i for i, e in enumerate(f["held_out/episode"][()])} if "held_out" in f else {}
        held_starts = f["held_out/starts"][()] if held else np.zeros(1, np.int64)
        held_contexts = f["held_out/context"][()] if held else np.zeros(0, np.int64)
    order = sorted([*pieces, *held])
    lengths = [
        max(t for _, _, t in pieces[e]) + steps + 1 if e in pieces else int(np.diff(held_starts)[held[e]])
        for e in order
    ]
    owners = [pieces[e][0][0] if e in pieces else int(held_contexts[held[e]]) for e in order]

    def episodes() -> Iterator[Episode]:
        with h5py.File(info.path, "r") as f, progress.bar("export: episodes", len(order)) as advance:
            for e, n, owner in zip(order, lengths, owners, strict=True):
                yield (
                    _joined(f, pieces[e], n, steps, owner)
                    if e in pieces
                    else _held(f, held[e], held_starts, owner)
                )
                advance()

    return Recording(lengths, episodes, contexts, info.domain, metadata, owners)


def _joined(f: h5py.File, pieces: list[tuple[int, int, int]], n: int, steps: int, owner: int) -> Episode:
    """An episode rebuilt from the trajectories cut from it (they overlap where the steps did not divide)."""
    frames = np.empty((n, *f["observations"].shape[3:]), np.uint8)
    actions = np.empty((n - 1, f["actions"].shape[-1]), np.float32)
    states = np.empty((n, f["states"].shape[-1]), np.float32)
    for c, j, first in pieces:
        frames[first : first + steps + 1] = f["observations"][c, j]
        actions[first : first + steps] = f["actions"][c, j]
        states[first : first + steps + 1] = f["states"][c, j]
    return Episode(frames, actions, states, owner)


def _held(f: h5py.File, i: int, starts: np.ndarray, owner: int) -> Episode:
    part = slice(int(starts[i]), int(starts[i + 1]))
    group = f["held_out"]
    actions = group["actions"][part][:-1].astype(np.float32)
    return Episode(group["frames"][part], actions, group["states"][part].astype(np.float32), owner)


def export_dataset(info: ArtifactInfo, fmt: str, out: Path) -> dict[str, object]:
    """Writes the dataset into the new folder `out` (built beside it and renamed into place when whole)."""
    module = format_module(fmt)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise HtmError(f"{out} already exists and is not an empty folder; name a new folder for the export")
    recording = dataset_recording(info)
    building = out.with_name(out.name + ".partial")
    shutil.rmtree(building, ignore_errors=True)
    building.mkdir(parents=True)
    try:
        module.write(recording, building)
        assert recording.contexts is not None and recording.domain is not None
        write_sidecar(
            building, recording.domain, recording.metadata, recording.episode_contexts(), recording.contexts
        )
        if out.exists():
            out.rmdir()
        building.rename(out)
    finally:
        shutil.rmtree(building, ignore_errors=True)
    return {"out": str(out.resolve()), "format": fmt, "dataset": info.id, "episodes": len(recording.lengths)}
