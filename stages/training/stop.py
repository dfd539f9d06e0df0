"""A training stopped by its scheduler or by Ctrl-C: SIGTERM and SIGINT are noted while a training runs,
and the loop saves a checkpoint at the next update's end and stops with `Stopped`."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

from artifacts.errors import HtmError

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class Stopped(HtmError):
    """A training saved its place after a signal; the process should exit with the signal's code."""

    def __init__(self, signum: int, message: str) -> None:
        super().__init__(message)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class StopSignals:
    """The first SIGTERM or SIGINT received while installed (None until one comes)."""

    def __init__(self) -> None:
        self.received: int | None = None

    def _note(self, signum: int, frame: FrameType | None) -> None:
        self.received = self.received or signum


@contextmanager
def stop_signals() -> Iterator[StopSignals]:
    """Notes SIGTERM and SIGINT instead of dying at once (in the main thread only; elsewhere the signals
    keep their handlers and nothing is noted)."""
    stop = StopSignals()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = {s: signal.signal(s, stop._note) for s in SIGNALS}
    try:
        yield stop
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
