"""robomimic's HDF5 layout: `data/demo_<i>/actions` (n, A), `obs/<key>` (n, ...) and `next_obs/<key>` (the
frame after each step); the frames are obs plus the last next_obs. `obs/<state key>` (htm's `htm_state`
where present) gives the states. Read with h5py alone."""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Episode, Recording
from stages.interchange.formats.keys import SourceKeys, pick_image, pick_state

FILE_NAME = "demo.hdf5"
IMAGE_KEY = "agentview_image"
STATE_KEY = "htm_state"


def source_file(source: Path) -> Path:
    if source.is_dir():
        found = sorted([*source.glob("*.hdf5"), *source.glob("*.h5")])
        if len(found) != 1:
            raise HtmError(f"{source} holds {len(found)} HDF5 files; name the file to import")
        return found[0]
    return source


def _demos(f: h5py.File, path: Path) -> list[str]:
    if "data" not in f or not isinstance(f["data"], h5py.Group):
        raise HtmError(f"{path} has no `data` group; a robomimic file holds data/demo_0, data/demo_1, ...")
    names = [name for name in f["data"] if re.fullmatch(r"demo_\d+", name)]
    return sorted(names, key=lambda name: int(name.split("_")[1]))


def _fields(group: h5py.Group) -> dict[str, tuple[int, ...]]:
    return {name: group[name].shape for name in group if isinstance(group[name], h5py.Dataset)}


def _images(group: h5py.Group) -> dict[str, tuple[int, ...]]:
    return {
        name: group[name].shape
        for name in group
        if isinstance(group[name], h5py.Dataset) and group[name].ndim == 4 and group[name].shape[-1] == 3
    }


def _frames(demo: h5py.Group, key: str) -> np.ndarray:
    """obs/<key>, with the frame after the last step where next_obs holds it."""
    observed = demo["obs"][key][()]
    if "next_obs" in demo and key in demo["next_obs"]:
        return np.concatenate([observed, demo["next_obs"][key][-1:]])
    return observed


def read(source: Path, keys: SourceKeys) -> Recording:
    path = source_file(source)
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise HtmError(f"{path} is not a readable HDF5 file ({exc}); it may be truncated") from exc
    with f:
        demos = _demos(f, path)
        if not demos:
            raise HtmError(f"{path} holds no demonstrations (data/demo_<i>)")
        first = f["data"][demos[0]]
        if "obs" not in first or "actions" not in first:
            raise HtmError(f"{path}: {demos[0]} has no `obs` group or `actions`; not a robomimic file")
        image = pick_image(_images(first["obs"]), keys.image, f"{path} ({demos[0]}/obs)")
        state = pick_state(_fields(first["obs"]), keys.state, (STATE_KEY,), str(path))
        extra = 1 if "next_obs" in first and image in first["next_obs"] else 0
        lengths = [f["data"][d]["obs"][image].shape[0] + extra for d in demos]

    def episodes() -> Iterator[Episode]:
        with h5py.File(path, "r") as f:
            for name in demos:
                demo = f["data"][name]
                frames = _frames(demo, image)
                # Without next_obs the last action leads past the last frame kept; fewer actions than
                # steps are left as they are, for the episode check to refuse.
                actions = demo["actions"][()][: len(frames) - 1]
                states = _frames(demo, state).astype(np.float32) if state else None
                yield Episode(frames, np.asarray(actions, np.float32), states)

    return Recording(lengths, episodes)


def write(recording: Recording, out: Path) -> None:
    with h5py.File(out / FILE_NAME, "w") as f:
        data = f.create_group("data")
        total = 0
        for index, episode in enumerate(recording.read()):
            demo = data.create_group(f"demo_{index}")
            steps = len(episode.actions)
            demo.create_dataset("actions", data=episode.actions)
            demo.create_dataset("rewards", data=np.zeros(steps, np.float32))
            demo.create_dataset("dones", data=np.eye(1, steps, steps - 1, dtype=np.int64)[0])
            sequences = {IMAGE_KEY: episode.frames}
            if episode.states is not None and episode.states.shape[1]:
                sequences[STATE_KEY] = episode.states
            for name, values in sequences.items():
                demo.create_dataset(f"obs/{name}", data=values[:-1], compression="gzip")
                demo.create_dataset(f"next_obs/{name}", data=values[1:], compression="gzip")
            demo.attrs["num_samples"] = steps
            total += steps
        data.attrs["total"] = total
        data.attrs["env_args"] = json.dumps(
            {"env_name": recording.domain or "unknown", "type": 0, "env_kwargs": {}}
        )
