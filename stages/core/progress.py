"""Progress bars and messages, always on stderr; silent when stderr is no terminal or with --quiet."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

_console = Console(stderr=True, highlight=False)
_state = {"bars": sys.stderr.isatty(), "quiet": False}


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
    """Yields `advance(n=1, **fields)`; draws a bar only when bars are on."""
    if not _state["bars"]:
        yield lambda n=1, **_: None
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
