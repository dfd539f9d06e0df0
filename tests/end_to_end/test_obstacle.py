"""The obstacle domain end to end on the tiny preset, through the command line."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from stages.data.tasks import read_tasks
from tests.helpers import htm, htm_in_process, mean_success, scored_again, stored_tasks, write_task


@pytest.mark.slow
def test_obstacle_domain_through_the_command_line(tmp_path: Path) -> None:
    """`htm run --domain obstacle --preset tiny`, then each stage command on the store it made."""
    store = tmp_path / "store"
    run = htm("run", "--domain", "obstacle", "--preset", "tiny", "--json", store=store)
    assert run.returncode == 0, run.stderr
    payload = json.loads(run.stdout)
    assert payload["tasks"] == 2 and payload["success_rate_tight"] <= payload["success_rate"]
    assert payload["detour_leave_pocket_tasks"] == 1 and payload["blocked_tasks"] >= 1
    with h5py.File(payload["artifact"], "r") as f:
        outcomes = scored_again(f, stored_tasks(f))
    assert payload["success_rate"] == pytest.approx(mean_success(outcomes), abs=1e-4)
    assert payload["success_rate_tight"] == pytest.approx(mean_success(outcomes, tight=True), abs=1e-4)
    assert payload["final_distance"] == pytest.approx(np.mean([o.final_distance for o in outcomes]), abs=1e-4)
    collected = json.loads(
        htm_in_process("collect", "--domain", "obstacle", "--preset", "tiny", "--json", store=store).stdout
    )
    assert collected["cached"] and collected["id"] == payload["stages"]["collect"]["id"]
    evaluated = json.loads(
        htm_in_process("evaluate", "--domain", "obstacle", "--preset", "tiny", "--json", store=store).stdout
    )
    assert evaluated["cached"] and evaluated["id"] == payload["id"]

    d = tmp_path / "task"
    made = write_task(d, "--domain", "obstacle", "--split", "test", "--index", "4", "--json")
    task = json.loads(made.stdout)
    assert task["blocked"] is True and task["detour"] == "far_end" and len(task["context"]["joints_xy"]) == 4
    executed = htm_in_process(
        "execute", "--task", str(d / "task.json"), "--preset", "tiny", "--json", store=store
    )
    assert executed.returncode == 0, executed.stderr
    result = json.loads(executed.stdout)
    with h5py.File(result["artifact"], "r") as f:
        (outcome,) = scored_again(f, read_tasks(d / "task.json"))
    assert result["detour"] == "far_end"
    assert result["success"] is outcome.success and result["success_tight"] is outcome.success_tight
    assert result["final_distance"] == pytest.approx(outcome.final_distance, abs=1e-4)
    assert result["closest_distance"] == pytest.approx(outcome.closest_distance, abs=1e-4)
    assert result["closest_distance"] <= result["final_distance"]
    assert Path(result["video"]).stat().st_size > 0 and cv2.imread(result["plan_strip"]) is not None

    untrained = json.loads((d / "task.json").read_text())
    untrained["context"]["joints_xy"] = [[-1.2, -1.2], [1.2, -1.2], [1.2, 1.2], [-1.2, 1.2]]
    untrained.update(start={"block_xy": [0.0, 0.0]}, goal={"block_xy": [0.5, 0.5]}, max_steps=3)
    (tmp_path / "big.json").write_text(json.dumps(untrained))
    warned = htm_in_process(
        "execute", "--task", str(tmp_path / "big.json"), "--preset", "tiny", "--json", store=store
    )
    assert warned.returncode == 0, warned.stderr
    assert "outside what was trained on" in warned.stderr
