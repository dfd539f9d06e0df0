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
    """The dataset's trajectories as episodes, read one context at a time."""
    with h5py.File(info.path, "r") as f:
        n_contexts, n_trajectories, frames = f["observations"].shape[:3]
        contexts = Contexts(f["contexts/images"][()], f["contexts/params"][()].astype(np.float32))
        metadata = read_json_attr(f, "domain_metadata") or {}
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
