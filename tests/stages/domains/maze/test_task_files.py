"""Bad maze task files through `htm execute --task`: one line on stderr, exit 1, the store unchanged."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import assert_one_line_error, htm_in_process

OPEN = [[1, 1, 1, 1, 1], [1, 0, 0, 0, 1], [1, 1, 1, 1, 1]]
SPLIT = [[1, 1, 1, 1, 1], [1, 0, 1, 0, 1], [1, 1, 1, 1, 1]]
CASES: dict[str, tuple[list[list[int]], list[float], list[float], str]] = {
    "not rectangular": ([[1, 1, 1], [1, 0, 1, 1], [1, 1, 1]], [0, 0], [0, 0], "is not rectangular"),
    "no free cell": ([[1, 1], [1, 1]], [0, 0], [0, 0], "has no free cell"),
    "not 0 or 1": ([[1, 1, 1], [1, 2, 1], [1, 1, 1]], [0, 0], [0, 0], "may hold only 0 (free) and 1 (wall)"),
    "start in a wall": (OPEN, [-2.0, 0.0], [1.0, 0.0], "the start state is invalid: the ball at [-2.0, 0.0]"),
    "goal in a wall": (OPEN, [-1.0, 0.0], [1.0, 1.0], "the goal state is invalid: the ball at [1.0, 1.0]"),
    "goal outside": (OPEN, [-1.0, 0.0], [4.0, 0.0], "is outside the 3x5 maze"),
    "unconnected": (SPLIT, [-1.0, 0.0], [1.0, 0.0], "no way through the maze joins the start's cell (1, 1)"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_bad_task_file_is_one_line_and_leaves_the_store_alone(case: str, tmp_path: Path) -> None:
    maze_map, start, goal, fragment = CASES[case]
    task = tmp_path / "task.json"
    task.write_text(
        json.dumps(
            {
                "domain": "maze",
                "context": {"maze_map": maze_map},
                "start": {"ball_xy": start},
                "goal": {"ball_xy": goal},
            }
        )
    )
    store = tmp_path / "store"
    store.mkdir()
    (store / "kept.txt").write_text("as it was\n")
    result = htm_in_process("execute", "--task", str(task), "--quiet", store=store)
    assert_one_line_error(result, fragment)
    assert result.stderr.count("\n") == 1 and result.stdout == ""
    assert sorted(p.name for p in store.rglob("*")) == ["kept.txt"]
