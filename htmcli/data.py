"""`htm collect` and `htm task`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from htmcli.options import (
    DomainOpt,
    ForceOpt,
    JsonOpt,
    PresetOpt,
    QuietOpt,
    SeedOpt,
    StoreOpt,
    WorkersOpt,
    at_least,
)
from htmcli.session import Session, checked_domain
from stages.config import CollectConfig, field_help, preset_config
from stages.domains import make_domain
from stages.tasks import SPLITS, held_out_task, write_task_dir


def _positive(cls: type, name: str, flag: str) -> object:
    return typer.Option(flag, help=field_help(cls, name), callback=at_least(1, flag))


def collect_command(
    domain: DomainOpt = "wall",
    contexts: Annotated[int | None, _positive(CollectConfig, "n_contexts", "--contexts")] = None,
    trajectories: Annotated[int | None, _positive(CollectConfig, "n_trajectories", "--trajectories")] = None,
    length: Annotated[int | None, _positive(CollectConfig, "trajectory_length", "--length")] = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    workers: WorkersOpt = None,
) -> None:
    """Collect random-action trajectories over many contexts. Writes a `dataset` artifact (images, actions,
    simulator states, one context image and the domain parameters per context). Resumes after a kill."""
    session = Session.open(store, json_out, quiet)
    config = preset_config(
        CollectConfig,
        preset,
        checked_domain(domain),
        n_contexts=contexts,
        n_trajectories=trajectories,
        trajectory_length=length,
    )
    from stages.collect import collect

    if workers is not None and workers < 1:
        raise HtmError(f"--workers must be at least 1, got {workers}")
    session.emit(collect(session.store, domain, config, seed, force, workers))


def task_command(
    out: Annotated[Path, typer.Option(help="Folder for task.json, context.png, start.png and goal.png.")],
    domain: DomainOpt = "wall",
    split: Annotated[
        str, typer.Option(help=f"Which contexts: {', '.join(SPLITS)} (test never overlaps training).")
    ] = "test",
    index: Annotated[
        int, typer.Option(help="Task number within the split (the domain's docs say which are blocked).")
    ] = 0,
    seed: SeedOpt = 0,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Write a held-out planning task: task.json (the task-file format) and its context, start and goal
    images. Reads nothing from the store."""
    session = Session.open(None, json_out, quiet)
    if index < 0:
        raise HtmError(f"--index must be 0 or more, got {index}")
    if split not in SPLITS:
        raise HtmError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    env = make_domain(checked_domain(domain))
    task = held_out_task(env, split, index, seed)
    task_file = write_task_dir(out, task, env)
    labels = env.task_labels(task.context, task.start, task.goal)
    env.close()
    payload = {
        "task": str(task_file.resolve()),
        "out": str(out.resolve()),
        **labels,
        **task.to_json(env),
    }
    session.emit_data(payload, str(task_file))
