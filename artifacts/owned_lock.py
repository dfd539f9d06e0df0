"""A lock that holds between hosts sharing a filesystem: a file created exclusively that names its owner.

`flock` does not hold between hosts on a network filesystem. Here the lock is a file made by hard-linking
a fully written file into place (atomic, and refused when the name exists); its owner refreshes its
modification time while it holds it. A waiting process takes the lock over once it is stale: its owner, on
this host, is no longer running, or its time was last refreshed longer ago than `stale_after`.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import threading
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

HOST_ENV = "HTM_HOST"
"""The host name a process gives in the locks it takes (default: the machine's name)."""
STALE_AFTER_S = 60.0
"""A lock not refreshed for this long is taken to belong to a process that died on another host."""
REFRESH_S = 10.0
POLL_S = 0.2


def this_host() -> str:
    return os.environ.get(HOST_ENV) or socket.gethostname()


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def read_owner(path: Path) -> dict[str, Any] | None:
    """The owner recorded in a lock file: host, pid and token (None when it is gone or unreadable)."""
    try:
        owner = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return owner if isinstance(owner, dict) else None


def _try_create(path: Path, owner: dict[str, Any]) -> bool:
    draft = path.with_name(f"{path.name}.{owner['token']}.draft")
    draft.write_text(json.dumps(owner))
    try:
        os.link(draft, path)
        return True
    except FileExistsError:
        return False
    finally:
        draft.unlink(missing_ok=True)


def is_stale(path: Path, owner: dict[str, Any] | None, stale_after: float) -> bool:
    """The lock's owner ran on this host and is gone, or nobody refreshed it for `stale_after` seconds."""
    if owner is not None and owner.get("host") == this_host() and not _running(int(owner.get("pid", -1))):
        return True
    try:
        return time.time() - path.stat().st_mtime > stale_after
    except FileNotFoundError:
        return False


def _take_over(path: Path, owner: dict[str, Any] | None) -> None:
    """Removes a stale lock file, unless someone replaced it with a fresh one since it was read."""
    moved = path.with_name(f"{path.name}.{uuid.uuid4().hex}.stale")
    try:
        os.rename(path, moved)
    except FileNotFoundError:
        return
    found = read_owner(moved)
    if owner is not None and found is not None and found.get("token") != owner.get("token"):
        with suppress(FileExistsError):
            os.link(moved, path)
    moved.unlink(missing_ok=True)


def _refresh(path: Path, token: str, stop: threading.Event, every: float) -> None:
    while not stop.wait(every):
        owner = read_owner(path)
        if owner is None or owner.get("token") != token:
            return
        with suppress(FileNotFoundError):
            os.utime(path)


@contextmanager
def owned_lock(
    path: Path, waiting_for: str, stale_after: float = STALE_AFTER_S, refresh_every: float = REFRESH_S
) -> Iterator[None]:
    """Hold the lock file `path`, waiting (and saying once on stderr what for) while another owner does."""
    owner = {"host": this_host(), "pid": os.getpid(), "token": uuid.uuid4().hex}
    told = False
    while not _try_create(path, owner):
        holder = read_owner(path)
        if is_stale(path, holder, stale_after):
            _take_over(path, holder)
            continue
        if not told:
            print(f"waiting: {waiting_for}", file=sys.stderr)
            told = True
        time.sleep(POLL_S)
    stop = threading.Event()
    keeper = threading.Thread(target=_refresh, args=(path, owner["token"], stop, refresh_every), daemon=True)
    keeper.start()
    try:
        yield
    finally:
        stop.set()
        keeper.join()
        if (read_owner(path) or {}).get("token") == owner["token"]:
            path.unlink(missing_ok=True)
