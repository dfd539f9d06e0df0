"""Faults a user meets: a disk that fills while a stage writes (a file-size limit stands for it)."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

from tests.helpers import assert_one_line_error, htm, htm_in_process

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
    rerun = htm(*COLLECT, "--json", store=store)
    assert rerun.returncode == 0, rerun.stderr
    assert Path(json.loads(rerun.stdout)["artifact"]).exists()
    assert htm_in_process("verify", store=store).returncode == 0
