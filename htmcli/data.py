"""`htm collect` and `htm task`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from htmcli.fields import Common, ConfigOption, Overrides, with_options
from htmcli.options import AddressOpt, DomainOpt, ExecutorOpt, WorkersOpt
from htmcli.session import checked_domain
from stages.core.config import CollectConfig
from stages.data.tasks import SPLITS, held_out_task, write_task_dir
from stages.domains import make_domain
from stages.settings.presets import preset_config

COLLECT_OPTIONS = (
    ConfigOption(CollectConfig, "n_contexts", 1, flag="--contexts"),
    ConfigOption(CollectConfig, "n_trajectories", 1, flag="--trajectories"),
    ConfigOption(CollectConfig, "trajectory_length", 1, flag="--length"),
)


@with_options(("store", "json_out", "force", "seed", "preset", "quiet"), COLLECT_OPTIONS)
def collect_command(
    domain: DomainOpt = "wall",
    *,
    overrides: Overrides,
    common: Common,
    workers: WorkersOpt = None,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
) -> None:
    """Collect random-action trajectories over many contexts. Writes a `dataset` artifact (images, actions,
    simulator states, one context image and the domain parameters per context). Resumes after a kill."""
    session = common.session()
    config = preset_config(CollectConfig, common.preset, checked_domain(domain), **overrides)
    from stages.core.ray_session import check_executor
    from stages.data.collect import collect

    check_executor(executor)
    if workers is not None and workers < 1:
        raise HtmError(f"--workers must be at least 1, got {workers}")
    on_ray = executor == "ray"
    session.emit(collect(session.store, domain, config, common.seed, common.force, workers, address, on_ray))


@with_options(("seed", "json_out", "quiet"))
def task_command(
    out: Annotated[Path, typer.Option(help="Folder for task.json, context.png, start.png and goal.png.")],
    domain: DomainOpt = "wall",
    split: Annotated[
        str, typer.Option(help=f"Which contexts: {', '.join(SPLITS)} (test never overlaps training).")
    ] = "test",
    index: Annotated[
        int, typer.Option(help="Task number within the split (the domain's docs say which are blocked).")
    ] = 0,
    *,
    common: Common,
) -> None:
    """Write a held-out planning task: task.json (the task-file format) and its context, start and goal
    images. Reads nothing from the store."""
    session = common.session()
    if index < 0:
        raise HtmError(f"--index must be 0 or more, got {index}")
    if split not in SPLITS:
        raise HtmError(f"unknown split {split!r}; choose one of {', '.join(SPLITS)}")
    env = make_domain(checked_domain(domain))
    task = held_out_task(env, split, index, common.seed)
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
