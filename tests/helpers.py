"""Helpers the tests share: the command line in its own process, damaged files, shapes and colour masks,
and episode outcomes scored again from the states an artifact stores."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import torch

from artifacts.h5io import read_json_attr
from stages.control.episode import Limits
from stages.core.config import ExecuteConfig
from stages.data.tasks import Task, domains_built_once, task_from_json
from stages.domains import domain_spec, make_domain
from stages.domains.obstacle import geometry as obstacle_geometry
from stages.settings.presets import preset_config

CPU = torch.device("cpu")

NO_CONTEXT = np.zeros(0, np.float32)
"""The arm domain's context: it has none."""

U_OPEN_LEFT = obstacle_geometry.chain_from_shape(
    np.array([-0.4, -0.4]), 0.0, np.full(3, 0.8), np.array([90.0, 90.0])
)
"""Obstacle joints (-0.4, -0.4), (0.4, -0.4), (0.4, 0.4), (-0.4, 0.4): a U whose mouth faces -x."""


def htm(
    *args: str, store: Path | None = None, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """`htm ARGS [--store STORE]` in its own process, as a shell runs it (HTM_DEBUG unset)."""
    full_env = {**os.environ, **(env or {})}
    full_env.pop("HTM_DEBUG", None)
    cmd = [sys.executable, "-m", "htmcli", *args]
    if store is not None:
        cmd += ["--store", str(store)]
    return subprocess.run(cmd, capture_output=True, text=True, env=full_env, timeout=300)


def htm_in_process(*args: str, store: Path | None = None) -> subprocess.CompletedProcess[str]:
    """`htm ARGS [--store STORE]` through the console entry point in this process (no interpreter start-up,
    which costs a few seconds with torch); its exit code, stdout and stderr as `htm`'s. Tests of what only a
    process shows (signals, a shell's stdout, the console script) use `htm`."""
    from htmcli.app import main

    argv = ["htm", *args, *(["--store", str(store)] if store is not None else [])]
    out, err = io.StringIO(), io.StringIO()
    saved_argv, saved_debug = sys.argv, os.environ.pop("HTM_DEBUG", None)
    code: int | str | None = 0
    try:
        sys.argv = argv
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
    except SystemExit as exit_:
        code = exit_.code
    finally:
        sys.argv = saved_argv
        if saved_debug is not None:
            os.environ["HTM_DEBUG"] = saved_debug
    returncode = code if isinstance(code, int) else (0 if code is None else 1)
    return subprocess.CompletedProcess(argv, returncode, out.getvalue(), err.getvalue())


def write_task(out: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """`htm task ARGS --out OUT` in this process, for tests needing its files; fails unless it exits 0."""
    result = htm_in_process("task", *args, "--out", str(out))
    assert result.returncode == 0, result.stderr
    return result


def assert_one_line_error(result: subprocess.CompletedProcess[str], fragment: str) -> None:
    """Exit 1, no traceback, and exactly one `htm: error:` line, which holds `fragment`."""
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("htm: error:")]
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def flip_byte_in_chunk(path: Path, dataset: str, chunk: int = 0) -> None:
    """Invert one byte inside a stored chunk of an HDF5 dataset, so its checksum no longer holds."""
    with h5py.File(path, "r") as f:
        offset = f[dataset].id.get_chunk_info(chunk).byte_offset
    with open(path, "r+b") as handle:
        handle.seek(offset + 10)
        byte = handle.read(1)
        handle.seek(offset + 10)
        handle.write(bytes([byte[0] ^ 0xFF]))


def pure_colour(image: np.ndarray, channel: int) -> np.ndarray:
    """Pixels strongly of one RGB channel (above 150) and weak in the other two (below 80)."""
    rgb = image.astype(int)
    others = [c for c in range(3) if c != channel]
    return (rgb[..., channel] > 150) & (rgb[..., others[0]] < 80) & (rgb[..., others[1]] < 80)


def render_states(domain: object, context: np.ndarray, states: list[list[float]]) -> np.ndarray:
    """(N, H, W, 3): the domain rendered at each state, in order."""
    images = []
    for state in states:
        domain.reset(context, np.asarray(state, np.float32))  # type: ignore[attr-defined]
        images.append(domain.render())  # type: ignore[attr-defined]
    return np.stack(images)


@dataclass(frozen=True)
class Outcome:
    """One episode scored from its stored states against its task's goal."""

    success: bool
    success_tight: bool | None
    final_distance: float
    closest_distance: float


def stored_tasks(f: h5py.File) -> list[Task]:
    """The tasks an evaluation artifact records, read back through the task-file format (one domain built
    for all of them, as a task file's lines share one)."""
    with domains_built_once() as domains:
        return [
            task_from_json(data, f"{f.filename} task {i}", domains)
            for i, data in enumerate(read_json_attr(f, "tasks"))
        ]


def scored_again(group: h5py.Group, tasks: list[Task], preset: str = "tiny") -> list[Outcome]:
    """Each `task-NNN/states` of `group` scored against task NNN's goal: the distance of every stored state
    by the domain's own metric (in the task's context), and success where the closest comes within the
    preset's threshold."""
    (name,) = {task.domain for task in tasks}
    domain, spec = make_domain(name), domain_spec(name)
    config = preset_config(ExecuteConfig, preset, name)
    outcomes = []
    for i, task in enumerate(tasks):
        domain.reset(task.context, task.start)
        distances = [domain.distance(state, task.goal) for state in group[f"task-{i:03d}/states"][()]]
        limits = Limits.of(config, task, spec)
        closest = min(distances)
        tight = None if limits.tight_threshold is None else bool(closest <= limits.tight_threshold)
        outcomes.append(
            Outcome(bool(closest <= limits.threshold), tight, float(distances[-1]), float(closest))
        )
    domain.close()
    return outcomes


def mean_success(outcomes: list[Outcome], tight: bool = False) -> float:
    return float(np.mean([o.success_tight if tight else o.success for o in outcomes]))


def per_task_mean(group: h5py.Group, name: str, tasks: int) -> float:
    """The mean over tasks of a number each `task-NNN` group keeps in its attributes (NaN left out)."""
    return float(np.nanmean([group[f"task-{i:03d}"].attrs[name] for i in range(tasks)]))
