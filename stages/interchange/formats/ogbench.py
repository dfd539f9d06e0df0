"""OGBench's `.npz` datasets: flat `observations` (N, H, W, 3) uint8, `actions` (N, A) and `terminals` (N,),
a terminal marking each episode's last frame (whose action leads nowhere); `qpos` (or htm's `states`) as
the states where present."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Episode, Recording
from stages.interchange.formats.keys import SourceKeys, pick_state
from stages.interchange.formats.npz_rows import NpzRows

FILE_NAME = "dataset.npz"
"""The file an export writes into its folder."""
USUAL_STATES = ("states", "qpos")


def source_file(source: Path) -> Path:
    if source.is_dir():
        found = sorted(source.glob("*.npz"))
        found = [p for p in found if not p.name.startswith("htm-")]
        if len(found) != 1:
            raise HtmError(f"{source} holds {len(found)} .npz datasets; name the file to import")
        return found[0]
    return source


def _episode_lengths(terminals: np.ndarray) -> list[int]:
    ends = np.flatnonzero(terminals > 0) + 1
    if len(ends) == 0 or ends[-1] != len(terminals):
        ends = np.append(ends, len(terminals))
    return np.diff(np.concatenate([[0], ends])).tolist()


def read(source: Path, keys: SourceKeys) -> Recording:
    path = source_file(source)
    arrays = NpzRows(path)
    missing = [name for name in ("observations", "actions", "terminals") if name not in arrays.fields]
    if missing:
        raise HtmError(
            f"{path} has no {', '.join(missing)} array; an OGBench dataset holds observations, actions "
            "and terminals"
        )
    n = arrays.shape("observations")[0]
    shapes = {name: arrays.shape(name) for name in ("observations", "actions", "terminals")}
    if len(shapes["observations"]) != 4 or shapes["observations"][-1] != 3:
        raise HtmError(
            f"{path}: observations have shape {shapes['observations']}; import a visual dataset "
            "(frames, height, width, 3)"
        )
    if shapes["actions"][0] != n or shapes["terminals"][0] != n:
        raise HtmError(
            f"{path}: {n} observations but {shapes['actions'][0]} actions and {shapes['terminals'][0]} "
            "terminals; OGBench stores one of each per frame"
        )
    state = pick_state({k: v[0] for k, v in arrays.fields.items()}, keys.state, USUAL_STATES, str(path))
    if state is not None and arrays.shape(state)[0] != n:
        raise HtmError(f"{path}: {arrays.shape(state)[0]} rows of {state} for {n} observations")
    lengths = _episode_lengths(arrays.whole("terminals"))

    def episodes() -> Iterator[Episode]:
        with ExitStack() as stack:
            frames = stack.enter_context(arrays.rows("observations"))
            actions = stack.enter_context(arrays.rows("actions"))
            states = stack.enter_context(arrays.rows(state)) if state else None
            for length in lengths:
                episode_states = states(length).astype(np.float32) if states else None
                yield Episode(frames(length), actions(length)[:-1].astype(np.float32), episode_states)

    return Recording(lengths, episodes)


def write(recording: Recording, out: Path) -> None:
    episodes = list(recording.read())
    terminals = np.concatenate(
        [np.eye(1, len(e.frames), len(e.frames) - 1, dtype=np.float32)[0] for e in episodes]
    )
    actions = np.concatenate([np.vstack([e.actions, np.zeros_like(e.actions[:1])]) for e in episodes])
    arrays = {
        "observations": np.concatenate([e.frames for e in episodes]),
        "actions": actions,
        "terminals": terminals,
    }
    if episodes[0].states is not None and episodes[0].states.shape[1]:
        arrays["states"] = np.concatenate([e.states for e in episodes if e.states is not None])
    np.savez_compressed(out / FILE_NAME, **arrays)  # type: ignore[arg-type]
