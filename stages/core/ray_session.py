"""Ray for the stages that spread their work over a cluster (`--executor ray`): imported on demand, started
on this machine when no cluster is named, and kept off stdout, which holds the command's result."""

from __future__ import annotations

import os
import socket
import sys
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stdout
from typing import Any

from artifacts.errors import HtmError

EXECUTORS = ("local", "ray")
RETRIES = 2
"""Times a Ray task is run again after its worker died."""
PROBE_SECONDS = 5.0
"""How long a named cluster's head may take to accept a connection before it counts as not there."""


def check_executor(executor: str) -> None:
    if executor not in EXECUTORS:
        raise HtmError(f"unknown --executor {executor!r}; choose one of {', '.join(EXECUTORS)}")


def ray_module() -> Any:
    try:
        import ray
    except ImportError:
        raise HtmError('--executor ray needs Ray; install it with pip install "htm[cluster]"') from None
    return ray


@contextmanager
def ray_session(address: str | None) -> Iterator[Any]:
    """Ray, connected to the cluster at `address` (else `RAY_ADDRESS`, else a Ray instance started here
    for the block and stopped after it); Ray's own notices (a worker died, a task is retried) go to stderr."""
    ray = ray_module()
    started_here = not ray.is_initialized()
    with redirect_stdout(sys.stderr):
        if started_here:
            address = address or os.environ.get("RAY_ADDRESS")
            if address:
                check_reachable(address)
            try:
                ray.init(address=address, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
            except ConnectionError as error:
                raise HtmError(f"no Ray cluster at {address}: {error}; {START_HINT}") from None
        try:
            yield ray
        finally:
            if started_here:
                ray.shutdown()


START_HINT = (
    "start one with `ray start --head` on its head node, or leave out --address to run on this machine"
)


def head_of(address: str) -> tuple[str, int] | None:
    """(host, port) of a `host:port` or `ray://host:port` address; None for `auto` or `local`."""
    bare = address.removeprefix("ray://")
    host, _, port = bare.rpartition(":")
    if not host or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def check_reachable(address: str) -> None:
    """One line (HtmError) when nothing accepts connections at a named cluster's head, instead of Ray's
    retries, which go on for minutes."""
    head = head_of(address)
    if head is None:
        return
    try:
        socket.create_connection(head, timeout=PROBE_SECONDS).close()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise HtmError(f"no Ray cluster answers at {address} ({reason}); {START_HINT}") from None


def cluster_cpus(ray: Any) -> int:
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


def chunks(indices: list[int], n: int) -> list[list[int]]:
    """`indices` in at most n runs of near-equal length, in order."""
    n = max(1, min(n, len(indices)))
    size, extra = divmod(len(indices), n)
    out, start = [], 0
    for k in range(n):
        stop = start + size + (k < extra)
        out.append(indices[start:stop])
        start = stop
    return out
