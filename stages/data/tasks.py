"""Planning tasks: a context, a start and a goal, read from and written to the task-file format."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

from artifacts.errors import HtmError
from artifacts.keys import canonical_json
from stages.core import progress
from stages.core.seeds import context_rng, stress_task_rng, test_task_rng, train_task_rng
from stages.data.images import save_png
from stages.domains import make_domain, stress_split
from stages.domains.base import Domain
from stages.domains.pool import DomainPool

SPLITS = ("test", "train", "stress")


@dataclass(frozen=True)
class Task:
    domain: str
    context: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    max_steps: int | None = None
    replan_every: int | None = None
    threshold: float | None = None
    stratum: str | None = None
    """The kind of difficulty a stress task was drawn for (None for other tasks)."""

    def to_json(self, domain: Domain) -> dict[str, Any]:
        data: dict[str, Any] = {
            "domain": self.domain,
            "context": domain.context_to_json(self.context),
            "start": domain.state_to_json(self.start),
            "goal": domain.state_to_json(self.goal),
        }
        for name in ("max_steps", "replan_every", "threshold", "stratum"):
            if getattr(self, name) is not None:
                data[name] = getattr(self, name)
        return data


def held_out_task(domain: Domain, split: str, index: int, seed: int = 0) -> Task:
    """Task `index` of a split: `test` draws from a stream disjoint from training (the domain decides what
    kind of task each index is), `train` from training context `index` of collection `seed`, `stress` from
    the domain's stress split (its strata taking turns)."""
    if split == "stress":
        return _stress_task(domain, index)
    if split == "test":
        context, start, goal = domain.sample_test_task(test_task_rng(index), index)
    elif split == "train":
        context = domain.sample_context(context_rng(seed, index))
        start, goal = _valid_pair(domain, context, train_task_rng(seed, index))
    else:
        raise HtmError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    return Task(domain.spec.name, context, start, goal)


def domain_stress_split(domain_name: str) -> ModuleType:
    """The module drawing a domain's stress tasks; an error when the domain has none."""
    split = stress_split(domain_name)
    if split is None:
        raise HtmError(f"the {domain_name} domain has no stress split; use --split test")
    return split


def _stress_task(domain: Domain, index: int) -> Task:
    split = domain_stress_split(domain.spec.name)
    stratum = split.stratum_of(index)
    context, start, goal = split.stress_task(domain, stress_task_rng(index), stratum)
    return Task(domain.spec.name, context, start, goal, stratum=stratum)


def split_size(domain_name: str, split: str, default: int) -> int:
    """How many tasks `htm evaluate` runs from a split when not told: all stress tasks, else `default`."""
    return int(domain_stress_split(domain_name).TASKS) if split == "stress" else default


def _valid_pair(
    domain: Domain, context: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    return domain.sample_state(context, rng), domain.sample_state(context, rng)


@contextmanager
def domains_built_once() -> Iterator[dict[str, Domain]]:
    """Domains by name for `task_from_json` to build once and reuse across many tasks (a simulator can take
    seconds to build); all of them are closed when the block ends."""
    domains: dict[str, Domain] = {}
    try:
        yield domains
    finally:
        for domain in domains.values():
            domain.close()


def task_from_json(data: Any, where: str, domains: dict[str, Domain] | None = None) -> Task:
    """A task read from its JSON object and checked by its domain, which comes from `domains` (of
    `domains_built_once`) when given, else is built for this task alone."""
    if not isinstance(data, dict):
        raise HtmError(f"{where}: a task must be a JSON object with domain, context, start and goal")
    missing = [k for k in ("domain", "context", "start", "goal") if k not in data]
    if missing:
        raise HtmError(f"{where}: the task lacks {', '.join(missing)}; see `htm task --help` for the format")
    name = str(data["domain"])
    owned = domains is None
    domains = {} if domains is None else domains
    if name not in domains:
        try:
            domains[name] = make_domain(name)
        except ValueError as exc:
            raise HtmError(f"{where}: {exc}") from exc
    domain = domains[name]
    try:
        context = domain.context_from_json(data["context"])
        start, goal = domain.state_from_json(data["start"]), domain.state_from_json(data["goal"])
    except (ValueError, TypeError, KeyError) as exc:
        raise HtmError(f"{where}: {exc}") from exc
    for role, state in (("start", start), ("goal", goal)):
        problem = domain.validate_state(context, state)
        if problem:
            raise HtmError(f"{where}: the {role} state is invalid: {problem}")
    task_problem = getattr(domain, "validate_task", None)
    problem = task_problem(context, start, goal) if task_problem is not None else None
    if problem:
        raise HtmError(f"{where}: {problem}")
    for warning in domain.context_warnings(context):
        progress.warn(f"{where}: {warning}")
    if owned:
        domain.close()
    return Task(
        domain=name,
        context=context,
        start=start,
        goal=goal,
        max_steps=_optional(data, "max_steps", int, where),
        replan_every=_optional(data, "replan_every", int, where),
        threshold=_optional(data, "threshold", float, where),
        stratum=_stratum(data, where),
    )


def _stratum(data: dict[str, Any], where: str) -> str | None:
    value = data.get("stratum")
    if value is not None and not isinstance(value, str):
        raise HtmError(f"{where}: stratum must be a string, got {value!r}")
    return value


def _optional(data: dict[str, Any], name: str, cast: type, where: str) -> Any:
    if name not in data:
        return None
    try:
        value = cast(data[name])
    except (TypeError, ValueError) as exc:
        raise HtmError(f"{where}: {name} must be a number, got {data[name]!r}") from exc
    if value <= 0:
        raise HtmError(f"{where}: {name} must be positive, got {value}")
    return value


def read_tasks(path: Path) -> list[Task]:
    """One JSON task, or many tasks one JSON object per line."""
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise HtmError(
            f"task file {path} {what}; pass a task file such as one written by `htm task --out DIR`"
        )
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise HtmError(
            f"task file {path} is not UTF-8 text (byte {exc.start} is {exc.object[exc.start]:#04x}); "
            "a task file is JSON, see `htm execute --help`"
        ) from exc
    try:
        return [task_from_json(json.loads(text), str(path))]
    except json.JSONDecodeError:
        pass
    tasks: list[Task] = []
    with domains_built_once() as domains:
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                data = json.loads(line)
            except json.JSONDecodeError as exc:
                raise HtmError(
                    f"{path}:{number}: not valid JSON ({exc.msg}); one task object per line"
                ) from exc
            tasks.append(task_from_json(data, f"{path}:{number}", domains))
    if not tasks:
        raise HtmError(f"task file {path} holds no task")
    return tasks


def render_task(domain: Domain, task: Task) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Context, start and goal images of a task."""
    domain.reset(task.context, task.goal)
    goal = domain.render()
    context = domain.render_context()
    domain.reset(task.context, task.start)
    return context, domain.render(), goal


def write_task_dir(out: Path, task: Task, domain: Domain) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    context, start, goal = render_task(domain, task)
    for name, image in (("context", context), ("start", start), ("goal", goal)):
        save_png(out / f"{name}.png", image)
    task_file = out / "task.json"
    task_file.write_text(json.dumps(task.to_json(domain), indent=2) + "\n")
    return task_file


def tasks_to_json(tasks: list[Task]) -> list[dict[str, Any]]:
    """The task-file form of every task, building each domain once."""
    with DomainPool() as pool:
        return [t.to_json(pool.get(t.domain)) for t in tasks]


def tasks_digest(tasks: list[Task]) -> str:
    """Content hash of a task list, part of the cache key of whatever runs it."""
    return hashlib.sha256(canonical_json(tasks_to_json(tasks)).encode()).hexdigest()


def held_out_tasks(domain_name: str, n_tasks: int, split: str = "test") -> list[Task]:
    """The first `n_tasks` held-out tasks of a domain's `test` or `stress` split."""
    if split not in ("test", "stress"):
        raise HtmError(f"unknown held-out split {split!r}; choose test or stress")
    domain = make_domain(domain_name)
    tasks = [held_out_task(domain, split, i) for i in range(n_tasks)]
    domain.close()
    return tasks
