"""Progress where stderr is no terminal: a line now and then, none with --quiet."""

from __future__ import annotations

import pytest

from stages.core import progress


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    """progress's monotonic clock, set by the test; progress without a terminal; its lines collected."""
    now = [0.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    monkeypatch.setitem(progress._state, "bars", False)
    monkeypatch.setitem(progress._state, "quiet", False)
    return now


def collected(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    lines: list[str] = []
    monkeypatch.setattr(progress, "log", lines.append)
    return lines


def test_without_a_terminal_a_bar_writes_a_line_once_the_interval_has_passed(
    clock: list[float], monkeypatch: pytest.MonkeyPatch
) -> None:
    lines = collected(monkeypatch)
    with progress.bar("train-cpc", 100) as advance:
        clock[0] = progress.LINE_EVERY_S - 1
        advance(epoch="1/4", loss="3.2")
        assert lines == []
        clock[0] = progress.LINE_EVERY_S
        advance(epoch="1/4", loss="3.1")
        advance(epoch="1/4", loss="3.0")
        clock[0] = 2 * progress.LINE_EVERY_S + 0.5
        advance(3, epoch="2/4", loss="2.9")
    assert lines == ["train-cpc: 2 of 100 epoch=1/4 loss=3.1", "train-cpc: 6 of 100 epoch=2/4 loss=2.9"]


def test_quiet_writes_no_progress_lines(clock: list[float], monkeypatch: pytest.MonkeyPatch) -> None:
    lines = collected(monkeypatch)
    progress.configure(quiet=True)
    with progress.bar("collect", 10) as advance:
        clock[0] = 10 * progress.LINE_EVERY_S
        advance()
    assert lines == []
