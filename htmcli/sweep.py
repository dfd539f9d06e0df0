"""`htm sweep`: the comparison grid of domains, methods and seeds in one command."""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from artifacts.errors import HtmError
from htmcli.evaluation import MethodsOpt, ReportOpt, Tasks
from htmcli.fields import Common, with_options
from htmcli.options import AddressOpt, ExecutorOpt
from htmcli.session import checked_domain
from stages.core import progress
from stages.core.precision import resolve as resolve_precision
from stages.core.ray_session import check_executor

if TYPE_CHECKING:
    from artifacts.store import ArtifactInfo
    from stages.orchestration.sweep import Cell

DomainsOpt = Annotated[
    str | None,
    typer.Option("--domains", help="Comma-separated domains of the grid [default: every domain]."),
]
SeedsOpt = Annotated[str, typer.Option("--seeds", help="Comma-separated seeds; each is a cell of its own.")]
DryRunOpt = Annotated[
    bool, typer.Option("--dry-run", help="List every stage of the grid as cached or to run, and run nothing.")
]
SweepWorkersOpt = Annotated[
    int | None,
    typer.Option(
        "--workers",
        help="Cells run side by side, the cores divided among them [default: one per cell, at most one "
        "per core].",
    ),
]


CpusOpt = Annotated[
    int, typer.Option("--cpus-per-cell", help="CPUs each cell asks Ray for (its torch threads).")
]
GpusOpt = Annotated[float, typer.Option("--gpus-per-cell", help="GPUs each cell asks Ray for.")]


def where_cells_run(device_name: str) -> str:
    """The device type whose precision the cells use when they run elsewhere (on Ray's workers)."""
    return "cuda" if device_name == "cuda" else "cpu"


def parse_seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(dict.fromkeys(int(part) for part in text.split(",") if part.strip()))
    except ValueError:
        raise HtmError(f"--seeds takes comma-separated integers, not {text!r}") from None
    if not seeds:
        raise HtmError("--seeds names no seed; pass e.g. --seeds 0,1,2")
    return seeds


def parse_domains(text: str | None) -> tuple[str, ...]:
    from stages.domains import domain_names

    if text is None:
        return tuple(domain_names())
    names = tuple(dict.fromkeys(checked_domain(part.strip()) for part in text.split(",") if part.strip()))
    if not names:
        raise HtmError("--domains names no domain")
    return names


@with_options(("store", "json_out", "device_name", "preset", "quiet", "precision"))
def sweep_command(
    domains: DomainsOpt = None,
    methods: MethodsOpt = "htm",
    seeds: SeedsOpt = "0",
    tasks: Tasks = None,
    report: ReportOpt = None,
    dry_run: DryRunOpt = False,
    workers: SweepWorkersOpt = None,
    executor: ExecutorOpt = "local",
    address: AddressOpt = None,
    cpus_per_cell: CpusOpt = 1,
    gpus_per_cell: GpusOpt = 0.0,
    *,
    common: Common,
) -> None:
    """Run the grid of every domain and seed (collect, the networks each method needs, one evaluation of
    all methods per cell) as cached stages, several cells at a time; with --report, one page per domain
    pooling its seeds. Restarted after a kill, it reruns only what is missing."""
    from stages.methods import parse_methods
    from stages.orchestration.registry import cell_status
    from stages.orchestration.sweep import Sweep
    from stages.orchestration.sweep_local import default_workers, run_local

    if workers is not None and workers < 1:
        raise HtmError(f"--workers must be at least 1, got {workers}")
    check_executor(executor)
    if cpus_per_cell < 1 or gpus_per_cell < 0:
        raise HtmError("--cpus-per-cell must be at least 1 and --gpus-per-cell at least 0")
    session = common.session()
    dev = common.device() if executor == "local" else None
    grid = Sweep(
        parse_domains(domains),
        parse_methods(methods),
        parse_seeds(seeds),
        common.preset,
        tasks,
        resolve_precision(common.precision, dev.type if dev else where_cells_run(common.device_name)),
    )
    skipped = grid.skipped()
    for line in skipped:
        progress.log(line)
    cells = grid.cells()
    if not cells:
        raise HtmError("no domain of the grid supports any of the methods; choose others with --methods")
    if dry_run:
        status = [
            (cell.label, s, info) for cell in cells for s, info in cell_status(session.store, cell).items()
        ]
        rows = [
            {"cell": label, "stage": stage, "cached": info is not None, "id": info.id if info else None}
            for label, stage, info in status
        ]
        lines = [f"{label:<18} {stage:<17} {stage_state(info)}" for label, stage, info in status]
        session.emit_data({"stages": rows, "skipped": skipped}, "\n".join(lines))
        return
    if executor == "ray":
        from stages.orchestration.sweep_ray import run_ray

        results = run_ray(session.store, cells, common.device_name, address, cpus_per_cell, gpus_per_cell)
    else:
        results = run_local(session.store, cells, common.device_name, workers or default_workers(len(cells)))
    payload: dict[str, object] = {"cells": results, "skipped": skipped}
    if report is not None:
        evaluations = {cell.label: results[cell.label]["evaluate"]["artifact"] for cell in cells}
        payload["report"] = str(write_reports(grid.domains, cells, evaluations, report))
    last = str(payload.get("report", "")) or "\n".join(r["evaluate"]["artifact"] for r in results.values())
    session.emit_data(payload, last)


def stage_state(artifact: ArtifactInfo | None) -> str:
    return "to run" if artifact is None else f"cached {artifact.id}"


def write_reports(
    domains: tuple[str, ...], cells: list[Cell], evaluations: dict[str, str], out: Path
) -> Path:
    """One report per domain pooling its seeds (`out/<domain>/index.html`) and `out/index.html` linking
    them."""
    from artifacts.store import read_info
    from stages.evaluation.report import write_report

    links = []
    for domain in domains:
        infos = [read_info(Path(evaluations[c.label])) for c in cells if c.domain == domain]
        if infos:
            write_report(infos, out / domain)
            name = html.escape(domain)
            links.append(f"<li><a href='{name}/index.html'>{name}</a>: {len(infos)} seeds</li>")
    index = out / "index.html"
    index.write_text(
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>htm sweep</title></head><body>"
        f"<h1>htm sweep</h1><ul>{''.join(links)}</ul></body></html>"
    )
    return index.resolve()
