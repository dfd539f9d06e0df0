"""`htm evaluate` and `htm run`."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from htmcli.options import (
    ConnectivityRef,
    CvaeRef,
    DeviceOpt,
    DomainOpt,
    ForceOpt,
    FramesRef,
    InverseRef,
    JsonOpt,
    PrecisionOpt,
    PresetOpt,
    QuietOpt,
    SeedOpt,
    StoreOpt,
    WorkersOpt,
    at_least,
)
from htmcli.planning import (
    AvoidAlike,
    AvoidStalled,
    Lookahead,
    MaxSteps,
    Prune,
    ReachMargin,
    RejectImplausible,
    ReplanEvery,
    Samples,
    Slack,
    Threshold,
    Weight,
    planning_settings,
    resolve_models,
)
from htmcli.session import Session, checked_domain, device
from stages import progress
from stages.config import EvaluateConfig, field_help, preset_config
from stages.pipeline import Pipeline, cached_run, run_pipeline
from stages.precision import resolve as resolve_precision
from stages.tasks import held_out_tasks, read_tasks, split_size

TaskFile = Annotated[Path | None, typer.Option(help="Run these tasks instead of the held-out test tasks.")]
Split = Annotated[
    str,
    typer.Option(
        help="Held-out tasks to run: test (the 20 ordinary tasks) or stress (narrow gaps, corners and "
        "the edges of the context range, labelled by stratum; all of them unless --tasks says fewer)."
    ),
]
Tasks = Annotated[
    int | None,
    typer.Option("--tasks", help=field_help(EvaluateConfig, "n_tasks"), callback=at_least(1, "--tasks")),
]


def evaluate_command(
    domain: DomainOpt = "wall",
    task_file: TaskFile = None,
    split: Split = "test",
    tasks: Tasks = None,
    cvae: CvaeRef = None,
    connectivity: ConnectivityRef = None,
    inverse: InverseRef = None,
    frames: FramesRef = None,
    samples: Samples = None,
    weight: Weight = None,
    reject_implausible: RejectImplausible = None,
    prune: Prune = None,
    slack: Slack = None,
    max_steps: MaxSteps = None,
    replan_every: ReplanEvery = None,
    threshold: Threshold = None,
    lookahead: Lookahead = None,
    reach_margin: ReachMargin = None,
    avoid_stalled: AvoidStalled = None,
    avoid_alike: AvoidAlike = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
) -> None:
    """Run HTM on held-out tasks (or a task file) and report success rate, mean final distance, mean steps
    and plan fidelity, feasibility and completeness. Reads the three models; writes an `evaluation`."""
    session = Session.open(store, json_out, quiet)
    dev = device(device_name)
    config = preset_config(EvaluateConfig, preset, checked_domain(domain), n_tasks=tasks)
    if task_file:
        task_list = read_tasks(task_file)
    else:
        n_tasks = tasks if tasks is not None else split_size(domain, split, config.n_tasks)
        task_list = held_out_tasks(domain, n_tasks, split)
    if not task_list:
        raise HtmError("--tasks must be at least 1")
    models = resolve_models(session, cvae, connectivity, inverse, task_list[0].domain, frames)
    settings = planning_settings(
        preset,
        task_list[0].domain,
        seed,
        n_samples=samples,
        weight=weight,
        reject_implausible=reject_implausible,
        prune=prune,
        prune_slack=slack,
        max_steps=max_steps,
        replan_every=replan_every,
        threshold=threshold,
        lookahead=lookahead,
        reach_margin=reach_margin,
        avoid_stalled=avoid_stalled,
        avoid_alike=avoid_alike,
        precision=resolve_precision(precision, dev.type),
    )
    from stages.evaluate import evaluate

    session.emit(evaluate(session.store, task_list, models, settings, dev, force))


def run_command(
    domain: DomainOpt = "wall",
    tasks: Tasks = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
    workers: WorkersOpt = None,
) -> None:
    """Run every stage in order (collect, train-cvae unless the domain plans over its dataset's frames,
    train-cpc, train-inverse, then evaluate on held-out tasks), reusing cached artifacts. Prints the
    evaluation; `--json` adds every stage's result."""
    session = Session.open(store, json_out, quiet)
    started = time.perf_counter()
    if workers is not None and workers < 1:
        raise HtmError(f"--workers must be at least 1, got {workers}")
    dev = device(device_name)
    pipeline = Pipeline.of(domain, preset, seed, tasks, resolve_precision(precision, dev.type))
    outcomes = None if force else cached_run(session.store, pipeline)
    if outcomes is None:
        outcomes = run_pipeline(session.store, pipeline, dev, force, workers)
    else:
        progress.log("run: every stage is cached")
    evaluation = outcomes["evaluate"]
    payload = {
        **evaluation.as_json(),
        "total_seconds": round(time.perf_counter() - started, 3),
        "cached": all(o.cached for o in outcomes.values()),
        "stages": {name: o.as_json() for name, o in outcomes.items()},
    }
    progress.log(json.dumps(evaluation.info.summary))
    session.emit_data(payload, str(evaluation.info.path))
