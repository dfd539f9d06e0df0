import json
from pathlib import Path

import numpy as np
import pytest

from artifacts.errors import HtmError
from stages.data.tasks import held_out_task, read_tasks
from stages.domains import make_domain


def task_file(tmp_path: Path, wall: list[float], start: list[float], goal: list[float]) -> Path:
    path = tmp_path / "task.json"
    task = {"domain": "wall", "context": {"wall_xy": wall}, "start": {"block_xy": start}}
    path.write_text(json.dumps({**task, "goal": {"block_xy": goal}}))
    return path


def test_values_at_the_documented_limits_are_accepted(tmp_path: Path) -> None:
    """Block at +-0.68 (table edge) and wall at +-0.74 / +-0.5, exactly, despite float32 rounding."""
    (task,) = read_tasks(task_file(tmp_path, [0.74, -0.5], [-0.68, 0.68], [-0.68, -0.68]))
    assert np.allclose(task.start, [-0.68, 0.68]) and np.allclose(task.context, [0.74, -0.5])


@pytest.mark.parametrize(
    ("wall", "block", "message"),
    [
        ([0.0, 0.0], [0.6801, 0.0], "outside [-0.68, 0.68]"),
        ([0.7401, 0.0], [-0.5, 0.0], "puts the wall off the table"),
    ],
)
def test_values_past_the_limits_are_refused(
    tmp_path: Path, wall: list[float], block: list[float], message: str
) -> None:
    with pytest.raises(HtmError, match=message.replace("[", r"\[").replace("]", r"\]")):
        read_tasks(task_file(tmp_path, wall, [-0.6, -0.6], block))


def test_a_binary_task_file_says_it_is_not_text(tmp_path: Path) -> None:
    path = tmp_path / "task.json"
    path.write_bytes(b'{"domain": \xff\xfe}')
    with pytest.raises(HtmError, match=r"not UTF-8 text \(byte 11 is 0xff\)"):
        read_tasks(path)


def test_a_task_file_builds_each_domain_once_and_closes_it(tmp_path: Path, monkeypatch) -> None:
    from stages.data import tasks as task_module

    built: list[object] = []
    closed: list[object] = []

    def counted(name: str) -> object:
        domain = make_domain(name)
        built.append(domain)
        original = domain.close
        domain.close = lambda: (closed.append(domain), original())[1]  # type: ignore[method-assign]
        return domain

    monkeypatch.setattr(task_module, "make_domain", counted)
    wall = make_domain("wall")
    lines = [json.dumps(held_out_task(wall, "test", i).to_json(wall)) for i in range(3)]
    wall.close()
    path = tmp_path / "tasks.jsonl"
    path.write_text("\n".join(lines) + "\n")
    assert len(read_tasks(path)) == 3
    assert len(built) == 1 and closed == built
