"""Progress bars and messages, always on stderr. Where stderr is no terminal (a CI log, a file), a bar is
a line now and then instead; --quiet silences both."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

_console = Console(stderr=True, highlight=False)
_state = {"bars": sys.stderr.isatty(), "quiet": False}

LINE_EVERY_S = 60.0
"""Where stderr is no terminal, a bar's progress is written as one line at most this often, so that a log
shows long work going on."""


def configure(quiet: bool) -> None:
    _state["quiet"] = quiet
    _state["bars"] = sys.stderr.isatty() and not quiet


def log(message: str) -> None:
    """A line for the user on stderr (suppressed by --quiet)."""
    if not _state["quiet"]:
        _console.print(message, markup=False, soft_wrap=True)


def warn(message: str) -> None:
    """A warning on stderr, shown even with --quiet."""
    _console.print(f"warning: {message}", markup=False, soft_wrap=True)


@contextmanager
def bar(description: str, total: int) -> Iterator[Callable[..., None]]:
    """Yields `advance(n=1, **fields)`; draws a bar when bars are on, and writes progress lines otherwise
    (nothing with --quiet)."""
    if not _state["bars"]:
        yield (lambda n=1, **_: None) if _state["quiet"] else _progress_lines(description, total)
        return
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[info]}"),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=_console, transient=True) as progress:
        task = progress.add_task(description, total=total, info="")

        def advance(n: int = 1, **fields: str) -> None:
            progress.update(task, advance=n, info=" ".join(f"{k}={v}" for k, v in fields.items()))

        yield advance


def _progress_lines(description: str, total: int) -> Callable[..., None]:
    """`advance(n=1, **fields)` that writes "description: done of total fields" once LINE_EVERY_S has passed
    since the bar began or since its last line."""
    done = 0
    last = time.monotonic()

    def advance(n: int = 1, **fields: str) -> None:
        nonlocal done, last
        done += n
        now = time.monotonic()
        if now - last >= LINE_EVERY_S:
            last = now
            info = "".join(f" {k}={v}" for k, v in fields.items())
            log(f"{description}: {done} of {total}{info}")

    return advance
