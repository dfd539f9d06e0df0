"""A folder of PNG frames: one subfolder per episode holding its frames (in name order, numbers compared as
numbers), `actions.csv` with one row per step (n - 1 rows for n frames) and optionally `states.csv` with one
row per frame; optionally `context.png` at the top, the environment's image."""

from __future__ import annotations

import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from artifacts.errors import HtmError
from stages.interchange.episodes import Episode, Recording
from stages.interchange.formats.keys import SourceKeys
from stages.interchange.pictures import read_picture, write_picture

PICTURES = (".png", ".jpg", ".jpeg")
ACTIONS, STATES, CONTEXT = "actions.csv", "states.csv", "context.png"


def _natural(path: Path) -> list[object]:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


def _frames_of(folder: Path) -> list[Path]:
    return sorted((p for p in folder.iterdir() if p.suffix.lower() in PICTURES), key=_natural)


def episode_folders(source: Path) -> list[Path]:
    if not source.is_dir():
        raise HtmError(f"{source} is not a folder; the folder format reads a folder of episode folders")
    return sorted((p for p in source.iterdir() if p.is_dir() and _frames_of(p)), key=_natural)


def _table(path: Path, rows: int, what: str) -> np.ndarray:
    if not path.is_file():
        raise HtmError(f"{path} is missing; each episode folder needs {ACTIONS} with one row per step")
    try:
        table = np.loadtxt(path, delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise HtmError(f"{path} is not a table of numbers separated by commas ({exc})") from exc
    if len(table) != rows:
        raise HtmError(f"{path} has {len(table)} rows; {rows} {what} need {rows} rows")
    return table.astype(np.float32)


def _episode(folder: Path) -> Episode:
    pictures = [read_picture(p) for p in _frames_of(folder)]
    shapes = sorted({p.shape for p in pictures})
    if len(shapes) > 1:
        raise HtmError(
            f"{folder}: frames of {len(shapes)} sizes ({shapes[0]} and {shapes[-1]}); all must match"
        )
    frames = np.stack(pictures)
    actions = _table(folder / ACTIONS, len(frames) - 1, "steps")
    states = _table(folder / STATES, len(frames), "frames") if (folder / STATES).exists() else None
    return Episode(frames, actions, states)


def read(source: Path, keys: SourceKeys) -> Recording:
    folders = episode_folders(source)
    lengths = [len(_frames_of(folder)) for folder in folders]

    def episodes() -> Iterator[Episode]:
        for folder in folders:
            yield _episode(folder)

    return Recording(lengths, episodes)


def context_picture(source: Path) -> np.ndarray | None:
    """The environment's image at the top of the folder, if there is one."""
    path = source / CONTEXT
    return read_picture(path) if path.is_file() else None


def write(recording: Recording, out: Path) -> None:
    for index, episode in enumerate(recording.read()):
        folder = out / f"episode_{index:05d}"
        folder.mkdir(parents=True)
        for t, frame in enumerate(episode.frames):
            write_picture(folder / f"{t:05d}.png", frame)
        # %.9g keeps every float32 exactly, so a re-import reads the same numbers.
        np.savetxt(folder / ACTIONS, episode.actions, fmt="%.9g", delimiter=",")
        if episode.states is not None and episode.states.shape[1]:
            np.savetxt(folder / STATES, episode.states, fmt="%.9g", delimiter=",")
