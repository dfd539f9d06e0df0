"""Block insertion end to end on the tiny preset, through the command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import cv2
import h5py
import numpy as np
import pytest

from stages.data.tasks import read_tasks
from stages.domains.insertion.domain import InsertionDomain, decode_shape
from stages.domains.insertion.scores import blue_mask, cell_area_px
from stages.domains.insertion.shapes import TRAIN_CELL_COUNTS, is_connected, is_passable
from tests.helpers import (
    assert_one_line_error,
    htm_in_process,
    mean_success,
    per_task_mean,
    scored_again,
    stored_tasks,
    write_task,
)
from tests.shared import shared_run


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    return shared_run(tmp_path_factory, "insertion-run", "run", "--domain", "insertion", "--preset", "tiny")


def test_collect_writes_training_shapes_only(tmp_path: Path) -> None:
    result = htm_in_process("collect", "--domain", "insertion", "--preset", "tiny", "--json", store=tmp_path)
    assert result.returncode == 0, result.stderr
    payload = json.loads(result.stdout)
    assert payload["domain"] == "insertion" and payload["contexts"] == 6
    with h5py.File(payload["artifact"]) as f:
        params = f["contexts/params"][:]
        shapes = [decode_shape(context) for context in params]
        observations, actions, states = f["observations"], f["actions"][:], f["states"][:]
        assert observations.shape == (6, 6, 11, 64, 64, 3)
        assert actions.shape == (6, 6, 10, 4) and np.all(np.abs(actions) <= 0.05)
        assert states.shape == (6, 6, 11, 3)
        context_images = f["contexts/images"][:]
    for cells, image in zip(shapes, context_images, strict=True):
        assert len(cells) in TRAIN_CELL_COUNTS and len(cells) not in (3, 6, 11)
        assert is_connected(cells) and is_passable(cells)
        assert blue_mask(image).sum() == pytest.approx(len(cells) * cell_area_px(64), rel=0.25)
    domain = InsertionDomain()
    for context, poses in zip(params, states, strict=True):
        domain.reset(context, poses[0, 0])
        for pose in poses.reshape(-1, 3):
            domain.scene.set_pose(pose)
            assert domain.penetration() <= 1e-3
    domain.close()


@pytest.mark.slow
def test_tiny_run_reports_difficulty_and_cell_counts(tiny_run: tuple[Path, dict[str, Any]]) -> None:
    store, payload = tiny_run
    assert set(payload["stages"]) == {"collect", "train-cvae", "train-cpc", "train-inverse", "evaluate"}
    assert payload["tasks"] == 2
    assert payload["difficulty_hard_tasks"] == 1 and payload["difficulty_easy_tasks"] == 1
    assert payload["cells_3_tasks"] == 2
    with h5py.File(payload["artifact"]) as f:
        assert list(f["results/difficulty"].asstr()[:]) == ["hard", "easy"]
        assert f["results/final_distance"].shape == (2,)
        hard, easy = scored_again(f, stored_tasks(f))
        for key in ("fidelity", "feasibility", "completeness"):
            assert payload[key] == pytest.approx(per_task_mean(f, key, 2), abs=1e-4), key
    assert payload["success_rate"] == pytest.approx(mean_success([hard, easy]), abs=1e-4)
    assert payload["difficulty_hard_success_rate"] == float(hard.success)
    assert payload["difficulty_easy_success_rate"] == float(easy.success)


@pytest.mark.slow
def test_task_plan_execute(tiny_run: tuple[Path, dict[str, Any]], tmp_path: Path) -> None:
    store, _ = tiny_run
    d = tmp_path / "task"
    made = write_task(d, "--domain", "insertion", "--split", "test", "--index", "1", "--json")
    task = json.loads((d / "task.json").read_text())
    assert task["domain"] == "insertion" and len(task["context"]["cells"]) == 3
    assert len(task["start"]["pose"]) == 3 and len(task["goal"]["pose"]) == 3
    assert json.loads(made.stdout)["difficulty"] == "easy"
    context = cv2.imread(str(d / "context.png"))
    assert context.shape == (64, 64, 3)
    assert blue_mask(context[..., ::-1]).sum() == pytest.approx(3 * cell_area_px(64), rel=0.25)
    images = [f"--{role}={d / role}.png" for role in ("context", "start", "goal")]
    planned = htm_in_process("plan", *images, "--preset", "tiny", "--json", store=store)
    assert planned.returncode == 0, planned.stderr
    assert Path(json.loads(planned.stdout)["strip"]).exists()
    executed = htm_in_process(
        "execute", "--task", str(d / "task.json"), "--preset", "tiny", "--json", store=store
    )
    assert executed.returncode == 0, executed.stderr
    result = json.loads(executed.stdout)
    with h5py.File(result["artifact"], "r") as f:
        (outcome,) = scored_again(f, read_tasks(d / "task.json"))
    assert result["success"] is outcome.success
    assert result["final_distance"] == pytest.approx(outcome.final_distance, abs=1e-4)
    assert result["difficulty"] == "easy" and result["cells"] == "3"


TASK = {"domain": "insertion", "context": {"cells": [[0, 0], [1, 0], [1, 1]]}}
GOOD_POSES = {"start": {"pose": [-0.2, 0.1, 0.0]}, "goal": {"pose": [0.2, -0.1, 1.0]}}


@pytest.mark.slow
@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"context": {"cells": [[0, 0], [1, 1]]}}, "not edge-connected"),
        ({"context": {"cells": [[0, 0], [1, 0], [0, 0]]}}, "repeats a cell"),
        ({"context": {"cells": [[x, y] for x in range(3) for y in range(3)]}}, "cannot pass the opening"),
        ({"start": {"pose": [0.0, 0.2, 0.0]}}, "start state is invalid: the shape at pose"),
        ({"goal": {"pose": [0.39, 0.0, 0.0]}}, "goal state is invalid: the shape at pose"),
        ({"goal": {"pose": [0.1, 0.0]}}, "'pose' must be a list of 3 finite numbers"),
    ],
)
def test_bad_insertion_tasks_are_one_line_errors(
    tiny_run: tuple[Path, dict[str, Any]], tmp_path: Path, change: dict[str, Any], fragment: str
) -> None:
    store, _ = tiny_run
    path = tmp_path / "task.json"
    path.write_text(json.dumps({**TASK, **GOOD_POSES, **change}))
    before = sorted(p.name for p in store.rglob("*.h5"))
    assert_one_line_error(htm_in_process("execute", "--task", str(path), store=store), fragment)
    assert sorted(p.name for p in store.rglob("*.h5")) == before
