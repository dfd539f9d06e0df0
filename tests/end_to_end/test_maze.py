"""The maze end to end on the tiny preset, through the command line."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from stages.domains.maze.layout import decode, is_connected, is_test_layout
from stages.domains.segmentation import green_mask
from tests.helpers import htm, mean_success, scored_again, stored_tasks


@pytest.mark.slow
def test_tiny_run_collects_training_mazes_and_scores_its_episodes(tmp_path: Path) -> None:
    result = htm("run", "--domain", "maze", "--preset", "tiny", "--json", store=tmp_path)
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert set(payload["stages"]) == {"collect", "train-cvae", "train-cpc", "train-inverse", "evaluate"}
    assert payload["tasks"] == 2 and payload["blocked_tasks"] == 2
    with h5py.File(payload["stages"]["collect"]["artifact"]) as f:
        contexts, images = f["contexts/params"][:], f["contexts/images"][:]
        assert f["observations"].shape == (4, 4, 11, 64, 64, 3)
        assert f["states"].shape == (4, 4, 11, 4) and np.all(np.abs(f["actions"][:]) <= 1.0)
    for context, image in zip(contexts, images, strict=True):
        maze_map = decode(context)
        assert maze_map.shape == (7, 7) and is_connected(maze_map) and not is_test_layout(maze_map)
        assert not green_mask(image).any()
    with h5py.File(payload["artifact"]) as f:
        outcomes = scored_again(f, stored_tasks(f))
    assert payload["success_rate"] == pytest.approx(mean_success(outcomes), abs=1e-4)
    assert payload["final_distance"] == pytest.approx(np.mean([o.final_distance for o in outcomes]), abs=1e-4)
