"""The per-key lock between hosts: exclusive, refreshed while held, taken over once its owner is gone."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from artifacts.owned_lock import HOST_ENV, is_stale, owned_lock, read_owner
from tests.helpers import htm_in_process

HOLD = """
import sys, time
from pathlib import Path
from artifacts.owned_lock import owned_lock
with owned_lock(Path(sys.argv[1]), "test"):
    Path(sys.argv[2]).write_text("held")
    time.sleep(float(sys.argv[3]))
"""


def write_owner(path: Path, host: str, pid: int, age_s: float) -> None:
    path.write_text(json.dumps({"host": host, "pid": pid, "token": "t"}))
    then = time.time() - age_s
    os.utime(path, (then, then))


def test_a_lock_held_on_another_host_makes_this_one_wait(tmp_path: Path, capsys) -> None:
    lock, held = tmp_path / "k.owner", tmp_path / "held"
    env = {**os.environ, HOST_ENV: "host-a", "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(lock), str(held), "1.5"], env=env)
    while not held.exists():
        time.sleep(0.05)
    assert read_owner(lock)["host"] == "host-a"
    started = time.perf_counter()
    with owned_lock(lock, "host-a's work"):
        waited = time.perf_counter() - started
        assert read_owner(lock)["pid"] == os.getpid()
    holder.wait(timeout=30)
    assert waited > 0.5 and "waiting: host-a's work" in capsys.readouterr().err
    assert not lock.exists()


def test_a_lock_nobody_refreshed_for_long_is_taken_over(tmp_path: Path) -> None:
    lock = tmp_path / "k.owner"
    write_owner(lock, "elsewhere", 1, age_s=120)
    with owned_lock(lock, "x", stale_after=60):
        assert read_owner(lock)["host"] != "elsewhere"
    assert not lock.exists() and list(tmp_path.iterdir()) == []


def test_staleness_by_host_pid_and_age(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(HOST_ENV, "here")
    lock = tmp_path / "k.owner"
    write_owner(lock, "elsewhere", os.getpid(), age_s=5)
    assert not is_stale(lock, read_owner(lock), stale_after=60)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    write_owner(lock, "here", dead.pid, age_s=5)
    assert is_stale(lock, read_owner(lock), stale_after=60)
    write_owner(lock, "here", os.getpid(), age_s=5)
    assert not is_stale(lock, read_owner(lock), stale_after=60)
    write_owner(lock, "elsewhere", 1, age_s=90)
    assert is_stale(lock, read_owner(lock), stale_after=60)


def test_the_owner_refreshes_the_lock_while_it_holds_it(tmp_path: Path) -> None:
    lock = tmp_path / "k.owner"
    with owned_lock(lock, "x", refresh_every=0.05):
        then = time.time() - 100
        os.utime(lock, (then, then))
        time.sleep(0.3)
        assert time.time() - lock.stat().st_mtime < 5


def test_two_hosts_asked_for_the_same_artifact_compute_it_once(tmp_path: Path) -> None:
    store = tmp_path / "store"
    args = [sys.executable, "-m", "htmcli", "collect", "--domain", "arm", "--preset", "tiny", "--json"]
    args += ["--store", str(store)]
    runs = [
        subprocess.Popen(args, env={**os.environ, HOST_ENV: host}, stdout=subprocess.PIPE, text=True)
        for host in ("host-a", "host-b")
    ]
    results = [json.loads(run.communicate(timeout=300)[0]) for run in runs]
    assert results[0]["id"] == results[1]["id"]
    assert sorted(r["cached"] for r in results) == [False, True]
    assert htm_in_process("verify", store=store).returncode == 0
