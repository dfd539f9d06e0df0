"""The cube domain (OGBench's visual single cube) through the command line on the tiny preset: play data
from OGBench's oracle, a memory graph over its frames, OGBench's tasks judged by its success test."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from stages.data.tasks import read_tasks
from tests.helpers import assert_one_line_error, htm_in_process, scored_again, stored_tasks, write_task
from tests.shared import shared_run


@pytest.fixture(scope="module")
def cube_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    return shared_run(
        tmp_path_factory, "cube-run", "run", "--domain", "cube", "--preset", "tiny", "--workers", "1"
    )


@pytest.mark.slow
def test_tiny_run_plans_over_the_memory_graph_on_ogbench_s_tasks(cube_run: tuple[Path, dict]) -> None:
    store, payload = cube_run
    assert set(payload["stages"]) == {"collect", "train-cpc", "train-inverse", "build-memory", "evaluate"}
    assert not (store / "cvae").exists()
    assert payload["stages"]["collect"]["frames"] == 6 * 11
    assert payload["task_task1_horizontal_tasks"] == 1 and payload["task_task2_vertical1_tasks"] == 1
    with h5py.File(payload["artifact"], "r") as f:
        tasks = stored_tasks(f)
        outcomes = scored_again(f, tasks)
        assert f["task-000/plan"][()].shape[1:] == (32, 32, 3), "plans at the networks' size"
    assert payload["success_rate"] == pytest.approx(np.mean([o.success for o in outcomes]), abs=1e-4)
    assert all(o.final_distance > 0 for o in outcomes)


@pytest.mark.slow
def test_the_data_s_frames_are_the_renders_an_execution_sees(cube_run: tuple[Path, dict]) -> None:
    from stages.domains import make_domain
    from stages.domains.one_environment import NO_CONTEXT

    _, payload = cube_run
    with h5py.File(payload["stages"]["collect"]["artifact"], "r") as f:
        frames, states = f["observations"][0, :, ::5], f["states"][0, :, ::5]
    cube = make_domain("cube")
    for frame, state in zip(frames.reshape(-1, 64, 64, 3), states.reshape(-1, states.shape[-1]), strict=True):
        cube.reset(NO_CONTEXT, state)
        change = np.abs(cube.render().astype(np.int16) - frame).mean()
        assert change < 0.5, "a stored state renders the frame collected from it (up to its float32 rounding)"
    cube.close()


def test_a_task_file_of_ogbench_s_fourth_task_holds_the_simulator_s_state(tmp_path: Path) -> None:
    task = tmp_path / "task"
    made = write_task(task, "--domain", "cube", "--split", "test", "--index", "3", "--json")
    assert json.loads(made.stdout)["task"] == "task4_diagonal1"
    spec = json.loads((task / "task.json").read_text())
    assert spec["context"] == {} and len(spec["start"]["qpos"]) == 21 and len(spec["goal"]["qvel"]) == 20
    (read,) = read_tasks(task / "task.json")
    assert np.linalg.norm(read.goal[14:17] - np.array([0.5, 0.2, 0.02])) < 0.005, "OGBench's fourth goal"


def test_a_cube_task_file_with_a_short_state_is_a_one_line_error(tmp_path: Path) -> None:
    task = {"domain": "cube", "context": {}, "start": {"qpos": [0.0] * 21}, "goal": {"qpos": [0.0] * 21}}
    path = tmp_path / "task.json"
    path.write_text(json.dumps(task))
    assert_one_line_error(htm_in_process("execute", "--task", str(path), store=tmp_path / "store"), "'qvel'")


def _write_ogbench_layout(dataset: Path, out: Path) -> Path:
    """The collected dataset as OGBench writes its own: flat frames, one action per frame (the terminal
    frame's leads nowhere), terminals, and the simulator's `qpos` and `qvel`."""
    with h5py.File(dataset, "r") as f:
        frames, actions, states = f["observations"][0], f["actions"][0], f["states"][0]
    steps = actions.shape[1]
    path = out / "visual-cube-single-play-v0.npz"
    out.mkdir()
    np.savez_compressed(
        path,
        observations=frames.reshape(-1, 64, 64, 3),
        actions=np.concatenate([np.vstack([a, np.zeros((1, 5), np.float32)]) for a in actions]),
        terminals=np.tile(np.r_[np.zeros(steps), 1.0], len(frames)).astype(np.float32),
        qpos=states[..., :21].reshape(-1, 21),
        qvel=states[..., 21:].reshape(-1, 20),
    )
    return path


@pytest.mark.slow
def test_a_recording_in_ogbench_s_layout_imports_as_the_cube_s_data_and_plans(
    cube_run: tuple[Path, dict], tmp_path: Path
) -> None:
    store, payload = cube_run
    collected = payload["stages"]["collect"]
    source = _write_ogbench_layout(Path(collected["artifact"]), tmp_path / "og")
    imported = htm_in_process(
        "import", str(source), "--format", "ogbench", "--domain", "cube", "--json", store=store
    )
    assert imported.returncode == 0, imported.stderr
    info = json.loads(imported.stdout)
    assert info["domain"] == "cube" and info["frames"] == 6 * 11
    with h5py.File(info["artifact"], "r") as f, h5py.File(collected["artifact"], "r") as g:
        assert np.array_equal(f["observations"][()], g["observations"][()])
        assert np.array_equal(f["states"][()], g["states"][()])
        assert json.loads(f.attrs["domain_metadata"])["name"] == "cube"
    trained = htm_in_process("train-cpc", "--dataset", info["id"], "--preset", "tiny", "--json", store=store)
    assert trained.returncode == 0, trained.stderr
    models = (
        "--connectivity",
        json.loads(trained.stdout)["id"],
        "--inverse",
        payload["stages"]["train-inverse"]["id"],
    )
    run = ("evaluate", "--domain", "cube", "--tasks", "1", "--frames", info["id"], *models, "--memory")
    evaluated = htm_in_process(*run, "--preset", "tiny", "--max-steps", "3", "--json", store=store)
    assert evaluated.returncode == 0, evaluated.stderr
    assert json.loads(evaluated.stdout)["task_task1_horizontal_tasks"] == 1


@pytest.mark.slow
def test_the_report_sets_ogbench_s_published_table_beside_the_run(
    cube_run: tuple[Path, dict], tmp_path: Path
) -> None:
    store, payload = cube_run
    reported = htm_in_process("report", "--out", str(tmp_path / "report"), payload["id"], store=store)
    assert reported.returncode == 0, reported.stderr
    page = (tmp_path / "report" / "index.html").read_text()
    assert "Published on these tasks" in page and "HIQL" in page
    results = json.loads((tmp_path / "report" / "results.json").read_text())
    assert results["published"]["CRL"] == 0.31 and results["domain"] == "cube"
