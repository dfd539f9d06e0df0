"""Set-ups that the test processes of one run (`pytest -n`) build once and share: the first process to ask
builds one, the others wait for it and take a copy, so no two processes train the same tiny pipeline."""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from tests.helpers import htm


def shared_folder(tmp_path_factory: pytest.TempPathFactory, name: str) -> Path:
    """A folder every test process of this run sees: beside the processes' own temporary folders under
    pytest-xdist, else inside this process's own."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return root / f"shared-{name}"


@contextmanager
def built_once(folder: Path) -> Iterator[bool]:
    """Hold the folder's lock (other processes wait); yields whether it still has to be built, and marks it
    built when the block ends without an error."""
    folder.mkdir(parents=True, exist_ok=True)
    done = folder / ".built"
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield not done.exists()
            done.touch()
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def shared_run(
    tmp_path_factory: pytest.TempPathFactory, name: str, *args: str
) -> tuple[Path, dict[str, Any]]:
    """`htm ARGS --json` into a store built once per test run (in its own process, as a shell runs it),
    copied into this process's own folder so that what its tests write stays theirs; the command's JSON
    with its paths pointing into the copy."""
    folder = shared_folder(tmp_path_factory, name)
    built = folder / "store"
    with built_once(folder) as to_build:
        if to_build:
            result = htm(*args, "--json", store=built)
            assert result.returncode == 0, result.stderr
            (folder / "payload.json").write_text(result.stdout)
    copy = tmp_path_factory.mktemp(name) / "store"
    shutil.copytree(built, copy)
    payload = (folder / "payload.json").read_text()
    return copy, json.loads(payload.replace(json.dumps(str(built))[1:-1], json.dumps(str(copy))[1:-1]))
