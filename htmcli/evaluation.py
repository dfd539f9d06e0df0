"""`htm evaluate` and `htm run`."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Annotated

import typer

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from htmcli.fields import STAGE, Common, Overrides, with_options
from htmcli.options import (
    AddressOpt,
    ConnectivityRef,
    CvaeRef,
    DomainOpt,
    ExecutorOpt,
    FramesRef,
    InverseRef,
    WorkersOpt,
    at_least,
    ref_option,
)
from htmcli.planning import EXECUTE_OPTIONS, planning_settings, resolve_models
from htmcli.session import Session, checked_domain
from htmcli.train import MEMORY_OPTIONS, memory_config
from stages.core import progress
from stages.core.config import EvaluateConfig
from stages.core.field_help import field_help
from stages.core.precision import resolve as resolve_precision
from stages.data.tasks import held_out_tasks, read_tasks, split_size
from stages.methods import DEFAULT_METHODS
from stages.orchestration.cell import Cell
from stages.orchestration.run import cached_run, run_pipeline
from stages.settings.presets import preset_config

MethodsOpt = Annotated[
    str,
    typer.Option(
        "--methods",
        help="Comma-separated planning methods run on the same tasks: htm, sptm, sptm-threshold, vf-mse, "
        "vf-green, inverse, and the ablation entries cpc-binary, cpc-energy, cpc-density, bce-binary, "
        "bce-energy, bce-density.",
    ),
]
ReportOpt = Annotated[
    Path | None,
    typer.Option("--report", help="Also write a static HTML report (index.html) of the evaluation here."),
]
ClassifierRef = Annotated[str | None, ref_option("classifier")]
VideoRef = Annotated[str | None, ref_option("video")]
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


@with_options(STAGE, EXECUTE_OPTIONS)
def evaluate_command(
    domain: DomainOpt = "wall",
    task_file: TaskFile = None,
    split: Split = "test",
    tasks: Tasks = None,
    cvae: CvaeRef = None,
    connectivity: ConnectivityRef = None,
    inverse: InverseRef = None,
    frames: FramesRef = None,
    methods: MethodsOpt = "htm",
    classifier: ClassifierRef = None,
    video: VideoRef = None,
    report: ReportOpt = None,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    *,
    overrides: Overrides,
    common: Common,
) -> None:
    """Run planning methods (HTM by default) on held-out tasks (or a task file) and report per method the
    success rate, final distance, steps, plan fidelity, feasibility and completeness and seconds per plan,
    with 95% confidence intervals. Reads the three models (and a `classifier` or `video` model for the
    methods that use one); writes one `evaluation`, and with --report a page comparing the methods."""
    from stages.core.ray_session import check_executor

    check_executor(executor)
    session = common.session()
    dev = common.device()
    from stages.methods import get_method, parse_methods, refuse_unsupported

    chosen = [get_method(name).configured(common.preset) for name in parse_methods(methods)]
    needs = {need for method in chosen for need in method.needs}
    config = preset_config(EvaluateConfig, common.preset, checked_domain(domain), n_tasks=tasks)
    if task_file:
        task_list = read_tasks(task_file)
    else:
        n_tasks = tasks if tasks is not None else split_size(domain, split, config.n_tasks)
        task_list = held_out_tasks(domain, n_tasks, split)
    if not task_list:
        raise HtmError("--tasks must be at least 1")
    domain_name = task_list[0].domain
    refuse_unsupported(chosen, domain_name)
    models = dataclasses.replace(
        resolve_models(session, cvae, connectivity, inverse, domain_name, frames),
        classifier=optional_model(session, classifier, "classifier", domain_name, needs),
        video=optional_model(session, video, "video", domain_name, needs),
    )
    settings = planning_settings(common, task_list[0].domain, overrides, dev.type)
    from stages.evaluation.evaluate import evaluate

    on_ray = executor == "ray"
    outcome = evaluate(session.store, task_list, models, settings, dev, common.force, chosen, address, on_ray)
    extra = {}
    if report is not None:
        from stages.evaluation.report import write_report

        extra["report"] = str(write_report([outcome.info], report).resolve())
    session.emit(outcome, **extra)


def optional_model(
    session: Session, ref: str | None, kind: str, domain: str, needs: set[str]
) -> ArtifactInfo | None:
    """The classifier or video model when a chosen method needs one, saying how to train it if missing."""
    if kind not in needs:
        return None
    if ref is None and not session.store.list_artifacts(kind, domain):
        raise HtmError(
            f"a chosen method needs a {kind} model and {session.store.root} has none for domain {domain!r}; "
            f"train one with `htm train-{kind}`"
        )
    return session.resolve(ref, kind, domain)


@with_options(("store", "json_out", "quiet"))
def report_command(
    evaluations: Annotated[
        list[str], typer.Argument(help="Evaluation artifacts (paths or ids) of the same methods and tasks.")
    ],
    out: Annotated[Path, typer.Option("--out", help="Folder for index.html and its pictures.")],
    *,
    common: Common,
) -> None:
    """Write the comparison page of one or more evaluations (e.g. one per seed: the table then shows means
    over seeds with their 95% intervals). Reads `evaluation` artifacts; writes index.html, success.png,
    results.md and results.json into --out."""
    session = common.session()
    infos = [session.resolve(ref, "evaluation") for ref in evaluations]
    from stages.evaluation.report import write_report

    index = write_report(infos, out).resolve()
    session.emit_data({"report": str(index), "evaluations": [i.id for i in infos]}, str(index))


@with_options(STAGE, MEMORY_OPTIONS)
def run_command(
    domain: DomainOpt = "wall",
    tasks: Tasks = None,
    *,
    overrides: Overrides,
    common: Common,
    workers: WorkersOpt = None,
) -> None:
    """Run every stage in order (collect, train-cvae unless the domain plans over its dataset's frames,
    train-cpc, train-inverse, then evaluate on held-out tasks), reusing cached artifacts. Prints the
    evaluation; `--json` adds every stage's result."""
    session = common.session()
    started = time.perf_counter()
    if workers is not None and workers < 1:
        raise HtmError(f"--workers must be at least 1, got {workers}")
    dev = common.device()
    precision = resolve_precision(common.precision, dev.type)
    memory = memory_config(common, overrides)
    checked_domain(domain)
    cell = Cell.of(domain, common.seed, DEFAULT_METHODS, common.preset, tasks, precision, memory, workers)
    outcomes = None if common.force else cached_run(session.store, cell)
    if outcomes is None:
        outcomes = run_pipeline(session.store, cell, dev, common.force)
    else:
        progress.log("run: every stage is cached")
    evaluation = outcomes["evaluate"]
    payload = {
        **evaluation.as_json(),
        "total_seconds": round(time.perf_counter() - started, 3),
        "cached": all(o.cached for o in outcomes.values()),
        "stages": {name: o.as_json() for name, o in outcomes.items()},
    }
    payload["report"] = str(run_report(evaluation.info).resolve())
    progress.log(json.dumps(evaluation.info.summary))
    progress.log(f"report page: {payload['report']}")
    session.emit_data(payload, str(evaluation.info.path))


def run_report(info: ArtifactInfo) -> Path:
    """The evaluation's report page beside it (removed with it by `htm rm` and `htm gc`)."""
    from stages.evaluation.report import write_report

    return write_report([info], info.path.with_name(f"{info.id}-report"))
