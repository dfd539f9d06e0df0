"""Minari datasets (`htm[minari]`): a dataset folder holding `data/` (`metadata.json` and the episodes, in
HDF5 or Arrow). Each episode has one more observation than actions; an observation is an image Box or a
Dict of spaces, of which one is the image and one may be the state (`state`, htm's own exports)."""

from __future__ import annotations

import os
import shutil
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Episode, Recording
from stages.interchange.formats.keys import SourceKeys, pick_image, pick_state

DATASET_ID = "htm/export-v0"
USUAL_STATES = ("state", "observation", "agent_pos")


def _minari() -> Any:
    try:
        import minari
    except ImportError as exc:
        raise HtmError("the minari format needs Minari: pip install 'htm[minari]'") from exc
    return minari


def _storage(source: Path) -> Any:
    _minari()
    from minari.dataset.minari_storage import MinariStorage

    data = source / "data" if (source / "data").is_dir() else source
    if not (data / "metadata.json").is_file():
        raise HtmError(f"{source} is not a Minari dataset folder (no data/metadata.json)")
    try:
        return MinariStorage.read(data)
    except Exception as exc:  # noqa: BLE001 - Minari raises many kinds for a damaged dataset
        raise HtmError(f"{source} cannot be read as a Minari dataset ({type(exc).__name__}: {exc})") from exc


def _is_image(space: Any) -> bool:
    shape: tuple[int, ...] = tuple(getattr(space, "shape", None) or ())
    return len(shape) == 3 and shape[-1] == 3 and getattr(space, "dtype", None) == np.uint8


def _fields(space: Any) -> tuple[dict[str, tuple[int, ...]], dict[str, tuple[int, ...]]]:
    """(image fields, flat fields) of an observation space; a Box is the field named ''."""
    subspaces = (
        dict(space.spaces) if hasattr(space, "spaces") and isinstance(space.spaces, dict) else {"": space}
    )
    images = {name: tuple(s.shape) for name, s in subspaces.items() if _is_image(s)}
    flat = {name: tuple(s.shape) for name, s in subspaces.items() if len(getattr(s, "shape", ()) or ()) == 1}
    return images, flat


def read(source: Path, keys: SourceKeys) -> Recording:
    storage = _storage(source)
    images, flat = _fields(storage.observation_space)
    image = pick_image(images, keys.image, str(source))
    state = pick_state(flat, keys.state, USUAL_STATES, str(source)) if "" not in images else None
    indices = list(range(storage.total_episodes))
    lengths = [int(meta["total_steps"]) + 1 for meta in storage.get_episode_metadata(indices)]

    def episodes() -> Iterator[Episode]:
        for index in indices:
            (data,) = storage.get_episodes([index])
            observations = data["observations"]
            frames = observations if image == "" else observations[image]
            states = None if state is None else np.asarray(observations[state], np.float32)
            yield Episode(np.asarray(frames), np.asarray(data["actions"], np.float32), states)

    return Recording(lengths, episodes)


def write(recording: Recording, out: Path) -> None:
    minari = _minari()
    import gymnasium as gym
    from minari.data_collector import EpisodeBuffer

    buffers, spaces = [], None
    for index, episode in enumerate(recording.read()):
        image_space = gym.spaces.Box(0, 255, episode.frames.shape[1:], np.uint8)
        has_states = episode.states is not None and episode.states.shape[1] > 0
        observations: Any = episode.frames
        observation_space: Any = image_space
        if has_states:
            assert episode.states is not None
            observations = {"image": episode.frames, "state": episode.states}
            state_space = gym.spaces.Box(-np.inf, np.inf, episode.states.shape[1:], np.float32)
            observation_space = gym.spaces.Dict({"image": image_space, "state": state_space})
        steps = len(episode.actions)
        bound = float(np.abs(episode.actions).max(initial=1.0))
        spaces = spaces or (
            observation_space,
            gym.spaces.Box(-bound, bound, episode.actions.shape[1:], np.float32),
        )
        buffers.append(
            EpisodeBuffer(
                id=index,
                observations=observations,
                actions=episode.actions,
                rewards=np.zeros(steps, np.float32),
                terminations=np.zeros(steps, bool),
                truncations=np.eye(1, steps, steps - 1, dtype=bool)[0],
            )
        )
    assert spaces is not None
    with tempfile.TemporaryDirectory(dir=out.resolve()) as root, warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # Minari warns of metadata an export has no use for (author, env spec)
        saved = os.environ.get("MINARI_DATASETS_PATH")
        os.environ["MINARI_DATASETS_PATH"] = root
        try:
            minari.create_dataset_from_buffers(
                DATASET_ID,
                buffers,
                observation_space=spaces[0],
                action_space=spaces[1],
                algorithm_name="htm export",
                description=f"htm dataset of the {recording.domain or 'imported'} domain",
                data_format="hdf5",
                jpeg_encoding=False,
            )
        finally:
            if saved is None:
                os.environ.pop("MINARI_DATASETS_PATH", None)
            else:
                os.environ["MINARI_DATASETS_PATH"] = saved
        shutil.move(str(Path(root) / DATASET_ID / "data"), str(out / "data"))
