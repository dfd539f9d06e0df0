"""Faults a user meets: a disk that fills while a stage writes (a file-size limit stands for it), a store
on a read-only file system."""

from __future__ import annotations

import errno
import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from htmcli.app import unexpected_error_line
from tests.helpers import assert_one_line_error, htm_in_process

COLLECT = ["collect", "--domain", "wall", "--preset", "tiny", "--workers", "1"]


def limited_to(size: int) -> None:
    """In the child: writes beyond ``size`` bytes fail with EFBIG, as on a full disk, instead of SIGXFSZ."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (size, size))


def test_a_full_disk_leaves_no_partial_file_and_the_rerun_after_freeing_space_finishes(
    tmp_path: Path,
) -> None:
    store = tmp_path / "s"
    cmd = [sys.executable, "-m", "htmcli", *COLLECT, "--store", str(store)]
    env = {k: v for k, v in os.environ.items() if k != "HTM_DEBUG"}
    full = subprocess.run(
        cmd, capture_output=True, text=True, env=env, preexec_fn=lambda: limited_to(400_000)
    )
    assert_one_line_error(full, "the disk is full while computing dataset-")
    assert "running the same command again resumes from it once space is freed" in full.stderr
    leftovers = [p for p in store.rglob("*") if p.is_file() and (".tmp" in p.name or p.suffix == ".partial")]
    assert not leftovers, "no half-written file is left behind"
    assert not list(store.glob("dataset/*.h5"))
    assert htm_in_process("verify", store=store).returncode == 0
    rerun = htm_in_process(*COLLECT, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    assert Path(json.loads(rerun.stdout)["artifact"]).exists()
    assert htm_in_process("verify", store=store).returncode == 0


def read_only_copy(source: Path, mount_point: Path) -> bool:
    """Bind-mount ``source`` read-only at ``mount_point`` (False where this machine does not allow it)."""
    mount_point.mkdir()
    bound = subprocess.run(["mount", "--bind", str(source), str(mount_point)], capture_output=True)
    if bound.returncode != 0:
        return False
    readonly = subprocess.run(["mount", "-o", "remount,bind,ro", str(mount_point)], capture_output=True)
    if readonly.returncode != 0:
        subprocess.run(["umount", str(mount_point)], capture_output=True)
        return False
    return True


def test_a_read_only_store_reads_and_serves_cached_stages_and_refuses_writes_in_one_line(
    tmp_path: Path,
) -> None:
    source = tmp_path / "store"
    made = htm_in_process(*COLLECT, "--json", store=source)
    assert made.returncode == 0, made.stderr
    dataset = json.loads(made.stdout)["id"]
    mounted = tmp_path / "ro"
    if not read_only_copy(source, mounted):
        pytest.skip("this machine does not allow a read-only bind mount")
    try:
        for args in (["ls"], ["verify"], ["show", dataset]):
            result = htm_in_process(*args, store=mounted)
            assert result.returncode == 0, (args, result.stderr)
        cached = htm_in_process(*COLLECT, "--json", store=mounted)
        assert cached.returncode == 0 and json.loads(cached.stdout)["cached"] is True, cached.stderr
        refused = htm_in_process(*COLLECT, "--seed", "5", store=mounted)
        assert_one_line_error(
            refused, "is on a read-only file system, and this command must write to the store"
        )
    finally:
        subprocess.run(["umount", str(mounted)], capture_output=True)


def test_the_read_only_line_names_the_path() -> None:
    line = unexpected_error_line(
        OSError(errno.EROFS, "Read-only file system", "/data/store/.work/store.lock")
    )
    assert line.startswith("/data/store/.work/store.lock is on a read-only file system")
