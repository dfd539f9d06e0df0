"""Your own data through the command line, with no simulator: import, train, plan over the frames, judge
the plans against the data, export."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.helpers import assert_one_line_error, htm, htm_in_process
from tests.stages.interchange.recordings import dot_episodes, write_folder, write_ogbench


@pytest.mark.slow
def test_an_imported_recording_plans_and_is_judged_offline(tmp_path: Path) -> None:
    store = tmp_path / "store"
    episodes = dot_episodes((12, 11, 12, 13, 12, 12))
    source = write_ogbench(episodes, tmp_path / "recording")
    imported = htm("import", str(source), "--format", "ogbench", "--held-out", "2", "--json", store=store)
    assert imported.returncode == 0, imported.stderr
    dataset = json.loads(imported.stdout)
    assert (dataset["domain"], dataset["episodes"], dataset["held_out_episodes"]) == ("imported", 6, 2)
    again = htm_in_process(
        "import", str(source), "--format", "ogbench", "--held-out", "2", "--json", store=store
    )
    assert json.loads(again.stdout)["cached"] and json.loads(again.stdout)["id"] == dataset["id"]

    trained = htm_in_process("train-cpc", "--preset", "tiny", "--json", store=store)
    assert trained.returncode == 0, trained.stderr
    follower = htm_in_process("train-inverse", "--preset", "tiny", "--json", store=store)
    assert follower.returncode == 0, follower.stderr
    assert json.loads(follower.stdout)["action_error"] >= 0.0
    start, goal = tmp_path / "start.png", tmp_path / "goal.png"
    for path, frame in ((start, episodes[0].frames[0]), (goal, episodes[0].frames[-1])):
        cv2.imwrite(str(path), cv2.cvtColor(cv2.resize(frame[:, 4:44], (64, 64)), cv2.COLOR_RGB2BGR))
    args = ["plan", "--frames", dataset["id"], "--start", str(start), "--goal", str(goal), "--preset", "tiny"]
    plan = htm_in_process(*args, "--json", store=store)
    assert plan.returncode == 0, plan.stderr
    assert json.loads(plan.stdout)["length"] >= 2 and Path(json.loads(plan.stdout)["strip"]).is_file()

    judged = htm_in_process(
        "evaluate-offline", "--preset", "tiny", "--tasks", "5", "--steps-apart", "6", "--json", store=store
    )
    assert judged.returncode == 0, judged.stderr
    summary = json.loads(judged.stdout)
    assert (
        summary["tasks"] == 5
        and 0.0 <= summary["data_step_share"] <= 1.0
        and Path(summary["plans"]).is_file()
    )

    execute = htm_in_process("evaluate", "--domain", "imported", store=store)
    assert_one_line_error(execute, "unknown domain 'imported'")

    out = tmp_path / "exported"
    exported = htm_in_process("export", dataset["id"], "--format", "folder", "--out", str(out), store=store)
    assert exported.returncode == 0, exported.stderr
    exported_lengths = [len(list(p.glob("*.png"))) for p in sorted(out.glob("episode_*"))]
    assert exported_lengths == [12, 11, 12, 13, 12, 12]  # the source's episodes, held-out ones included
    np.testing.assert_allclose(
        np.loadtxt(out / "episode_00005" / "actions.csv", delimiter=","), episodes[5].actions
    )


@pytest.mark.slow
def test_an_import_killed_halfway_leaves_no_artifact_and_runs_again(tmp_path: Path) -> None:
    store = tmp_path / "store"
    source = write_folder(dot_episodes((60,) * 60), tmp_path / "recording")
    command = [
        sys.executable,
        "-m",
        "htmcli",
        "import",
        str(source),
        "--format",
        "folder",
        "--store",
        str(store),
    ]
    started = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not list((store / "dataset").glob("*.partial")) and time.monotonic() < deadline:
        if started.poll() is not None:
            pytest.fail("the import finished before it could be killed")
        time.sleep(0.01)
    started.send_signal(signal.SIGKILL)
    started.wait()
    assert not list((store / "dataset").glob("*.h5"))
    again = htm_in_process("import", str(source), "--format", "folder", "--json", store=store)
    assert again.returncode == 0, again.stderr
    assert not json.loads(again.stdout)["cached"] and json.loads(again.stdout)["episodes"] == 60
    assert not list((store / "dataset").glob("*.partial"))
    assert htm_in_process("verify", store=store).returncode == 0
