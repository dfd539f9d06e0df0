"""SIGKILL each long stage at seeded random moments: the store still verifies and a rerun completes."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from artifacts.store import Store
from artifacts.verify import artifact_paths, verify_artifact
from tests.helpers import htm_in_process

KILLS_PER_STAGE = 2
TRAINING = ["--preset", "tiny", "--seed", "1", "--epochs", "3", "--batches-per-epoch", "8"]


def stages(pipeline) -> dict[str, tuple[list[str], float]]:  # noqa: ANN001
    """Each long stage's arguments, and about how long it computes (on an idle 2-core machine)."""
    data = ["--dataset", pipeline.dataset.id]
    return {
        "collect": (["collect", "--preset", "tiny", "--seed", "1", "--contexts", "4"], 1.0),
        "train-cvae": (["train-cvae", *data, *TRAINING], 1.5),
        "train-cpc": (["train-cpc", *data, "--cvae", pipeline.cvae.id, *TRAINING], 3.0),
        "train-inverse": (["train-inverse", *data, *TRAINING], 1.5),
        "evaluate": (["evaluate", "--preset", "tiny", "--seed", "1", "--tasks", "1"], 2.0),
    }


def killed_after(args: list[str], store: Path, seconds: float) -> None:
    """Start the stage, wait until it computes (its partial-work folder exists), then SIGKILL it later."""
    env = {**os.environ, "HTM_DEBUG": ""}
    cmd = [sys.executable, "-m", "htmcli", *args, "--store", str(store), "--quiet"]
    work = store / ".work"
    known = set(work.iterdir()) if work.exists() else set()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        if work.exists() and any(p.is_dir() for p in set(work.iterdir()) - known):
            break
        time.sleep(0.05)
    time.sleep(seconds)
    kill_with_children(proc)


def kill_with_children(proc: subprocess.Popen[bytes], wait_s: float = 15.0) -> list[int]:
    """SIGKILL the process; its child processes must end within `wait_s`. Returns them."""
    children = child_pids(proc.pid)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    deadline = time.monotonic() + wait_s
    while any(alive(pid) for pid in children) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in children if alive(pid)], "child processes outlived the killed one"
    return children


def child_pids(pid: int) -> list[int]:
    """The processes whose parent is `pid` (Linux /proc)."""
    children = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            children.append(int(stat.parent.name))
    return children


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.slow
@pytest.mark.parametrize("stage", ["collect", "train-cvae", "train-cpc", "train-inverse", "evaluate"])
def test_a_killed_stage_leaves_a_verifiable_store_and_resumes(stage: str, tiny_pipeline, tmp_path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    args, within = stages(tiny_pipeline)[stage]
    rng = np.random.default_rng(sorted(stages(tiny_pipeline)).index(stage))
    for moment in np.sort(rng.uniform(0.0, within, KILLS_PER_STAGE)):
        killed_after(args, store, float(moment))
        reports = [verify_artifact(Store(store), path) for path in artifact_paths(Store(store))]
        damage = [r.damage for r in reports if r.damaged]
        assert not damage, f"after a kill at {moment:.2f} s: {damage}"
    rerun = htm_in_process(*args, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    assert Path(json.loads(rerun.stdout)["artifact"]).exists()
    assert htm_in_process("verify", store=store).returncode == 0
    assert not list(store.glob("*/*.partial"))


@pytest.mark.slow
def test_a_stopped_training_says_where_it_stopped_and_the_rerun_resumes_there(
    tiny_pipeline, tmp_path
) -> None:
    signum = signal.SIGTERM  # SIGINT takes the same path (tests/stages/training/test_loop.py)
    store = tiny_pipeline.copy_store(tmp_path / "s").root
    args = ["train-inverse", "--dataset", tiny_pipeline.dataset.id, "--preset", "tiny", "--seed", "2"]
    args += ["--epochs", "40", "--batches-per-epoch", "8"]
    cmd = [sys.executable, "-m", "htmcli", *args, "--store", str(store)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(store.glob(".work/*/checkpoint.pt")) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, err
    line = err.strip().splitlines()[-1]
    name = signal.Signals(signum).name
    place = r"after epoch \d+ of 40(, update \d of 8)?"
    assert re.fullmatch(rf"htm: train-inverse: stopped by {name} {place}; the rerun resumes there", line), (
        line
    )
    rerun = htm_in_process(*args, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    assert json.loads(rerun.stdout)["resumed"] is True
    assert "train-inverse: resumed from epoch" in rerun.stderr


@pytest.mark.slow
def test_a_sweep_killed_halfway_leaves_no_process_behind_and_finishes_when_started_again(tmp_path) -> None:
    store = tmp_path / "s"
    grid = ["sweep", "--domains", "arm", "--methods", "htm", "--seeds", "0,1", "--preset", "tiny"]
    grid += ["--tasks", "1", "--workers", "2"]
    sweep = subprocess.Popen(
        [sys.executable, "-m", "htmcli", *grid, "--store", str(store), "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while not list(store.glob("dataset/*.h5")) and sweep.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert kill_with_children(sweep), "the sweep ran its cells in no pool"
    reports = [verify_artifact(Store(store), path) for path in artifact_paths(Store(store))]
    assert not [r.damage for r in reports if r.damaged]
    rerun = htm_in_process(*grid, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    cells = json.loads(rerun.stdout)["cells"]
    assert set(cells) == {"arm seed 0", "arm seed 1"}
    assert sum(stages["collect"]["cached"] for stages in cells.values()) >= 1
    assert htm_in_process("verify", store=store).returncode == 0
    assert not list(store.glob("*/*.partial"))
