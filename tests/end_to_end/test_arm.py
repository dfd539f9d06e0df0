"""The arm domain through the command line on the tiny preset: no CVAE, graphs over dataset frames."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from stages.data.images import resize
from stages.data.tasks import read_tasks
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
def arm_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    return shared_run(tmp_path_factory, "arm-run", "run", "--domain", "arm", "--preset", "tiny")


@pytest.mark.slow
def test_tiny_run_skips_the_cvae_and_evaluates_two_tasks(arm_run: tuple[Path, dict]) -> None:
    store, payload = arm_run
    assert set(payload["stages"]) == {"collect", "train-cpc", "train-inverse", "evaluate"}
    assert not (store / "cvae").exists()
    assert payload["tasks"] == 2 and payload["start_held_tasks"] == 1
    assert payload["stages"]["collect"]["frames"] == 12 * 11
    inverse = payload["stages"]["train-inverse"]
    assert {"kind_accuracy", "kind_accuracy_0", "kind_accuracy_1"} <= set(inverse)
    with h5py.File(inverse["artifact"], "r") as f:
        assert any(name.startswith("kind_head") for name in f["model"]), "the inverse model has no kind head"
    with h5py.File(payload["artifact"], "r") as f:
        plan = f["task-000/plan"][()]
        assert plan.ndim == 4 and plan.shape[-1] == 3 and len(plan) >= 2
        assert list(f["results/start_held"][()]) == [False, True]
        outcomes = scored_again(f, stored_tasks(f))
        assert payload["feasibility"] == pytest.approx(per_task_mean(f, "feasibility", 2), abs=1e-4)
    assert payload["success_rate"] == pytest.approx(mean_success(outcomes), abs=1e-4)
    again = json.loads(
        htm_in_process("run", "--domain", "arm", "--preset", "tiny", "--json", store=store).stdout
    )
    assert again["cached"] and again["artifact"] == payload["artifact"]


@pytest.mark.slow
def test_task_build_graph_plan_execute(arm_run: tuple[Path, dict], tmp_path: Path) -> None:
    store, payload = arm_run
    dataset = payload["stages"]["collect"]["id"]
    task = tmp_path / "task"
    made = write_task(task, "--domain", "arm", "--split", "test", "--index", "0", "--json")
    spec = json.loads((task / "task.json").read_text())
    assert spec["domain"] == "arm" and spec["context"] == {} and set(spec["start"]) == {"hand_xy", "block_xy"}
    assert json.loads(made.stdout)["start_held"] is False

    built = htm_in_process(
        "build-graph", "--frames", dataset, "--count", "30", "--seed", "1", "--json", store=store
    )
    assert built.returncode == 0, built.stderr
    graph = json.loads(built.stdout)
    assert graph["kind"] == "graph" and graph["nodes"] == 30
    with h5py.File(graph["artifact"], "r") as f:
        assert f["embeddings"].shape[0] == 30
    other = json.loads(
        htm_in_process(
            "build-graph", "--frames", dataset, "--count", "30", "--seed", "2", "--json", store=store
        ).stdout
    )
    assert other["id"] != graph["id"]

    images = ["--start", str(task / "start.png"), "--goal", str(task / "goal.png")]
    planned = htm_in_process("plan", "--frames", dataset, *images, "--preset", "tiny", "--json", store=store)
    assert planned.returncode == 0, planned.stderr
    plan = json.loads(planned.stdout)
    with h5py.File(plan["artifact"], "r") as f:
        nodes = f["nodes"][()]
        assert nodes[0] == 40 and nodes[-1] == 41, "start and goal follow the 40 frame nodes"

    executed = htm_in_process(
        "execute", "--task", str(task / "task.json"), "--preset", "tiny", "--json", store=store
    )
    assert executed.returncode == 0, executed.stderr
    result = json.loads(executed.stdout)
    with h5py.File(result["artifact"], "r") as f:
        (outcome,) = scored_again(f, read_tasks(task / "task.json"))
    assert result["success"] is outcome.success
    assert result["final_distance"] == pytest.approx(outcome.final_distance, abs=1e-4)
    assert result["start_held"] is False and np.isfinite(result["feasibility"])
    assert Path(result["video"]).stat().st_size > 0

    task_nodes = ("--task-nodes", "6", "--max-steps", "2")
    widened = htm_in_process(
        "execute", "--task", str(task / "task.json"), "--preset", "tiny", *task_nodes, "--json", store=store
    )
    assert widened.returncode == 0, widened.stderr
    assert json.loads(widened.stdout)["refined_nodes"] == 6, (
        "six dataset frames joined the graph before it planned"
    )


@pytest.mark.slow
def test_memory_graph_plans_and_executes_over_every_frame(arm_run: tuple[Path, dict], tmp_path: Path) -> None:
    store, payload = arm_run
    collected = payload["stages"]["collect"]
    task = tmp_path / "task"
    write_task(task, "--domain", "arm", "--split", "test", "--index", "1", "--json")
    images = ["--start", str(task / "start.png"), "--goal", str(task / "goal.png")]
    memory = ("--preset", "tiny", "--memory", "--json")
    planned = htm_in_process("plan", "--frames", collected["id"], *images, *memory, store=store)
    assert planned.returncode == 0, planned.stderr
    with h5py.File(json.loads(planned.stdout)["artifact"], "r") as f:
        nodes, plan = f["nodes"][()], f["images"][()]
    with h5py.File(collected["artifact"], "r") as f:
        frames = resize(f["observations"][()].reshape(-1, 64, 64, 3), plan.shape[1])
    assert nodes[0] == len(frames) and nodes[-1] == len(frames) + 1, "start and goal follow the 132 frames"
    for image, node in zip(plan[1:-1], nodes[1:-1], strict=True):
        assert np.array_equal(image, frames[node]), "every waypoint is the dataset's own frame"
    (built,) = (store / "memory").glob("*.h5")
    with h5py.File(built, "r") as f:
        assert f["embeddings"].shape[0] == len(frames) and f["shortcut_to"].shape == (len(frames), 8)
        assert (f["following"][()] >= 0).sum() == 12 * 10, "each trajectory's ten steps are edges"

    run = ("execute", "--task", str(task / "task.json"), *memory, "--max-steps", "5")
    executed = htm_in_process(*run, store=store)
    assert executed.returncode == 0, executed.stderr
    assert json.loads(executed.stdout)["start_held"] is True
    assert len(list((store / "memory").glob("*.h5"))) == 1, "the memory graph is built once"
    assert_one_line_error(htm_in_process(*run, "--task-nodes", "4", store=store), "holds every frame already")
    assert_one_line_error(
        htm_in_process(*run, "--memory-shortcuts", "sideways", store=store), "unknown --memory-shortcuts"
    )


@pytest.mark.slow
def test_planning_without_context_or_frames_and_both_sources_are_one_line_errors(
    arm_run: tuple[Path, dict], tmp_path: Path
) -> None:
    store, payload = arm_run
    image = str(tmp_path / "x.png")
    no_source = htm_in_process("plan", "--start", image, "--goal", image, store=store)
    assert_one_line_error(no_source, "--context is needed")
    dataset = payload["stages"]["collect"]["id"]
    both = htm_in_process("build-graph", "--frames", dataset, "--nodes", "nodes-000000000000", store=store)
    assert_one_line_error(both, "either --nodes or --frames")
    too_many = htm_in_process("build-graph", "--frames", dataset, "--count", "100000", store=store)
    assert_one_line_error(too_many, "--count must lie between 2 and the dataset's 132 frames")


def test_the_test_split_has_fourteen_tasks_across_the_wall_half_starting_free() -> None:
    from stages.data.tasks import held_out_tasks
    from stages.domains import make_domain
    from stages.domains.arm.domain import is_held

    tasks = held_out_tasks("arm", 14)
    arm = make_domain("arm")
    assert all(arm.is_blocked(t.context, t.start, t.goal) for t in tasks)  # type: ignore[attr-defined]
    assert sum(not is_held(t.start) for t in tasks) == 7 and all(is_held(t.goal) for t in tasks)
    arm.close()


@pytest.mark.parametrize(
    ("start", "fragment"),
    [
        ({"hand_xy": [0.0, 0.6], "block_xy": [0.2, 0.4]}, "too close to the wall"),
        ({"hand_xy": [0.2, 0.4], "block_xy": [-0.1, 0.61]}, "overlaps the wall"),
        ({"hand_xy": [0.2, 0.4]}, "missing key 'block_xy'"),
        ({"hand_xy": [0.9, 0.4], "block_xy": [0.2, 0.4]}, "outside the reachable area"),
    ],
)
def test_bad_arm_task_files_are_one_line_errors(tmp_path: Path, start: dict, fragment: str) -> None:
    goal = {"hand_xy": [0, 0.8], "block_xy": [0, 0.8]}
    task = {"domain": "arm", "context": {}, "start": start, "goal": goal}
    path = tmp_path / "task.json"
    path.write_text(json.dumps(task))
    assert_one_line_error(htm_in_process("execute", "--task", str(path), store=tmp_path / "store"), fragment)
