"""The whole tool on the tiny preset, driven through the command line as a shell pipeline would."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from stages.data.tasks import read_tasks
from tests.helpers import htm, htm_in_process, mean_success, scored_again, stored_tasks, write_task


@pytest.mark.slow
def test_tiny_run_then_everything_cached(tmp_path: Path) -> None:
    store = tmp_path / "store"
    first = htm("run", "--domain", "wall", "--preset", "tiny", "--json", store=store)
    assert first.returncode == 0, first.stderr
    payload = json.loads(first.stdout)
    assert set(payload["stages"]) == {"collect", "train-cvae", "train-cpc", "train-inverse", "evaluate"}
    assert not any(stage["cached"] for stage in payload["stages"].values())
    assert payload["tasks"] == 2
    with h5py.File(payload["artifact"], "r") as f:
        outcomes = scored_again(f, stored_tasks(f))
    assert payload["success_rate"] == pytest.approx(mean_success(outcomes), abs=1e-4)
    assert payload["final_distance"] == pytest.approx(np.mean([o.final_distance for o in outcomes]), abs=1e-4)
    second = json.loads(
        htm_in_process("run", "--domain", "wall", "--preset", "tiny", "--json", store=store).stdout
    )
    assert second["cached"] and all(stage["cached"] for stage in second["stages"].values())
    assert second["artifact"] == payload["artifact"]


@pytest.mark.slow
def test_task_plan_execute_evaluate(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    d = tmp_path / "task"
    write_task(d, "--domain", "wall", "--split", "test", "--index", "3")
    images = [
        "--context",
        str(d / "context.png"),
        "--start",
        str(d / "start.png"),
        "--goal",
        str(d / "goal.png"),
    ]
    planned = htm_in_process(
        "plan",
        *images,
        "--preset",
        "tiny",
        "--out",
        str(tmp_path / "strip.png"),
        "--gif",
        "--json",
        store=store,
    )
    assert planned.returncode == 0, planned.stderr
    plan = json.loads(planned.stdout)
    assert plan["kind"] == "plan" and Path(plan["artifact"]).exists()
    strip = cv2.imread(plan["strip"])
    assert strip is not None and strip.shape[0] == 128 and strip.shape[1] >= 2 * 128
    assert (tmp_path / "strip.png").read_bytes() == Path(plan["strip"]).read_bytes()
    assert Path(plan["gif"]).read_bytes()[:6] == b"GIF89a"
    plan_map = cv2.imread(plan["map"])
    assert plan_map is not None and plan_map.shape == (256, 256, 3)

    replanned = json.loads(
        htm_in_process(
            "plan", *images[:4], "--goal", str(d / "start.png"), "--preset", "tiny", "--json", store=store
        ).stdout
    )
    assert replanned["nodes"] == plan["nodes"] and replanned["graph"] == plan["graph"]
    assert replanned["id"] != plan["id"]

    executed = htm_in_process(
        "execute", "--task", str(d / "task.json"), "--preset", "tiny", "--json", store=store
    )
    assert executed.returncode == 0, executed.stderr
    result = json.loads(executed.stdout)
    with h5py.File(result["artifact"], "r") as f:
        (outcome,) = scored_again(f, read_tasks(d / "task.json"))
    assert result["success"] is outcome.success
    assert result["final_distance"] == pytest.approx(outcome.final_distance, abs=1e-4)
    assert Path(result["video"]).stat().st_size > 0 and Path(result["plan_strip"]).exists()

    many = tmp_path / "tasks.jsonl"
    lines = [json.loads((d / "task.json").read_text())] * 2
    lines[1] = {**lines[1], "start": lines[0]["goal"], "goal": lines[0]["start"], "max_steps": 10}
    many.write_text("\n".join(json.dumps(line) for line in lines) + "\n")
    evaluated = htm_in_process(
        "evaluate", "--task-file", str(many), "--preset", "tiny", "--json", store=store
    )
    assert evaluated.returncode == 0, evaluated.stderr
    summary = json.loads(evaluated.stdout)
    assert summary["tasks"] == 2
    for key in ("success_rate", "final_distance", "steps", "fidelity", "feasibility", "completeness"):
        assert key in summary
    assert "strata" not in summary
    with h5py.File(summary["artifact"], "r") as f:
        outcomes = scored_again(f, read_tasks(many))
    assert summary["success_rate"] == pytest.approx(mean_success(outcomes), abs=1e-4)

    stress = htm_in_process(
        "evaluate", "--split", "stress", "--tasks", "6", "--preset", "tiny", "--json", store=store
    )
    assert stress.returncode == 0, stress.stderr
    stressed = json.loads(stress.stdout)
    strata = stressed["strata"]
    assert {name: s["tasks"] for name, s in strata.items()} == {
        "narrow_gap": 2,
        "edge_corridor": 1,
        "wall_face": 1,
        "table_corner": 1,
        "in_gap": 1,
    }
    with h5py.File(stressed["artifact"], "r") as f:
        tasks = stored_tasks(f)
        outcomes = scored_again(f, tasks)
    for name, stratum in strata.items():
        scored = [o for o, t in zip(outcomes, tasks, strict=True) if t.stratum == name]
        assert stratum["success_rate"] == pytest.approx(mean_success(scored), abs=1e-4), name


@pytest.mark.slow
def test_sigkilled_training_resumes_from_its_last_epoch(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    for path in store.glob("cvae/*"):
        path.unlink()
    args = ["train-cvae", "--preset", "tiny", "--epochs", "16", "--batches-per-epoch", "10", "--json"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "htmcli", *args, "--store", str(store)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    while not list(store.glob(".work/*/checkpoint.pt")) and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not list(store.glob("cvae/*.h5"))
    resumed = htm_in_process(*args, store=store)
    assert resumed.returncode == 0, resumed.stderr
    payload = json.loads(resumed.stdout)
    assert payload["resumed"] is True and payload["resumed_from_epoch"] >= 1
    assert "resumed from epoch" in resumed.stderr
    assert not list(store.rglob("*.partial")) and not list(store.glob(".work/*/checkpoint.pt"))


@pytest.mark.slow
def test_hallucinate_then_build_graph_with_and_without_rejection(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    d = tmp_path / "task"
    write_task(d, "--domain", "wall", "--split", "test", "--index", "0")
    hallucinated = htm_in_process(
        "hallucinate", "--context", str(d / "context.png"), "--preset", "tiny", "--json", store=store
    )
    assert hallucinated.returncode == 0, hallucinated.stderr
    nodes = json.loads(hallucinated.stdout)
    assert cv2.imread(nodes["sheet"]) is not None and nodes["n_samples"] == 40
    built = json.loads(
        htm_in_process(
            "build-graph", "--nodes", nodes["id"], "--preset", "tiny", "--json", store=store
        ).stdout
    )
    assert built["nodes"] + built["rejected"] == 40
    if built["rejected"]:
        sheet = cv2.imread(built["rejected_sheet"])
        assert sheet is not None and sheet.shape[0] == 64 * -(-built["rejected"] // 20)
    else:
        assert built["rejected_sheet"] is None
    kept_all = htm_in_process(
        "build-graph", "--nodes", nodes["id"], "--keep-implausible", "--preset", "tiny", "--json", store=store
    )
    everything = json.loads(kept_all.stdout)
    assert everything["nodes"] == 40 and everything["rejected"] == 0 and everything["rejected_sheet"] is None
    assert everything["id"] != built["id"]
