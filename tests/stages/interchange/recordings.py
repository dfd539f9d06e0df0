"""A small recording to import: a dot moving over a wide (40 x 48) frame, its position the state, in
episodes of different lengths; and each format's layout written with h5py, NumPy and OpenCV alone."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import h5py
import numpy as np

from stages.interchange.episodes import Episode

LENGTHS = (7, 9, 6, 8)
"""Frames per episode."""
HEIGHT, WIDTH = 40, 48


def dot_episodes(lengths: tuple[int, ...] = LENGTHS, seed: int = 0) -> list[Episode]:
    rng = np.random.default_rng(seed)
    episodes = []
    for n in lengths:
        actions = rng.uniform(-2.0, 2.0, (n - 1, 2)).astype(np.float32)
        positions = np.cumsum(np.vstack([rng.uniform(12, 28, (1, 2)), actions]), axis=0).astype(np.float32)
        frames = np.zeros((n, HEIGHT, WIDTH, 3), np.uint8)
        frames[..., 1] = 40
        for t, (y, x) in enumerate(positions):
            cv2.circle(frames[t], (int(x) + 4, int(y)), 3, (250, 30, 30), -1)
        episodes.append(Episode(frames, actions, positions))
    return episodes


def write_folder(episodes: list[Episode], out: Path) -> Path:
    for i, episode in enumerate(episodes):
        folder = out / f"ep{i}"
        folder.mkdir(parents=True)
        for t, frame in enumerate(episode.frames):
            cv2.imwrite(str(folder / f"f{t}.png"), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        np.savetxt(folder / "actions.csv", episode.actions, fmt="%.9g", delimiter=",")
        np.savetxt(folder / "states.csv", episode.states, fmt="%.9g", delimiter=",")
    return out


def write_ogbench(episodes: list[Episode], out: Path) -> Path:
    """OGBench's flat arrays: one action per frame (the terminal frame's leads nowhere)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "visual-dot-play-v0.npz"
    terminals = np.concatenate([np.r_[np.zeros(len(e.frames) - 1), 1.0] for e in episodes]).astype(np.float32)
    np.savez_compressed(
        path,
        observations=np.concatenate([e.frames for e in episodes]),
        actions=np.concatenate([np.vstack([e.actions, np.full((1, 2), 9.0)]) for e in episodes]),
        terminals=terminals,
        qpos=np.concatenate([e.states for e in episodes]),
    )
    return path


def write_robomimic(episodes: list[Episode], out: Path) -> Path:
    """robomimic's layout: obs/next_obs per step; demos numbered out of name order (demo_10 after demo_2)."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "image.hdf5"
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        data.attrs["env_args"] = json.dumps({"env_name": "Dot", "type": 1})
        for i, episode in enumerate(episodes):
            assert episode.states is not None
            demo = data.create_group(f"demo_{[0, 1, 2, 10][i]}")
            demo["actions"] = episode.actions
            demo["obs/agentview_image"] = episode.frames[:-1]
            demo["next_obs/agentview_image"] = episode.frames[1:]
            demo["obs/robot0_eef_pos"] = episode.states[:-1]
            demo["next_obs/robot0_eef_pos"] = episode.states[1:]
            demo.attrs["num_samples"] = len(episode.actions)
    return path
