"""`htm hallucinate`, `htm build-graph`, `htm plan` and `htm execute`."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Annotated, Any, TypeVar

import h5py
import numpy as np
import typer

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from htmcli.options import (
    AllowStretchOpt,
    ConnectivityRef,
    CvaeRef,
    DeviceOpt,
    ForceOpt,
    FramesRef,
    InverseRef,
    JsonOpt,
    NodesRef,
    PrecisionOpt,
    PresetOpt,
    QuietOpt,
    SeedOpt,
    StoreOpt,
    at_least,
)
from htmcli.session import Session, device
from stages import progress
from stages.config import (
    ExecuteConfig,
    GraphConfig,
    HallucinateConfig,
    PlanConfig,
    field_help,
    preset_config,
)
from stages.domains import domain_spec
from stages.images import contact_sheet, load_image, save_png
from stages.planning import WEIGHTS
from stages.precision import resolve as resolve_precision
from stages.specs import Models, PlanningSettings
from stages.tasks import read_tasks

C = TypeVar("C")
ImagePath = Annotated[Path, typer.Option(help="A PNG or JPEG image.")]
Samples = Annotated[
    int | None,
    typer.Option(
        "--samples", help=field_help(HallucinateConfig, "n_samples"), callback=at_least(1, "--samples")
    ),
]
Weight = Annotated[str | None, typer.Option(help=field_help(GraphConfig, "weight"))]
Prune = Annotated[bool | None, typer.Option(help=field_help(PlanConfig, "prune"))]
RejectImplausible = Annotated[
    bool | None,
    typer.Option(
        "--reject-implausible/--keep-implausible", help=field_help(GraphConfig, "reject_implausible")
    ),
]
Slack = Annotated[float | None, typer.Option("--slack", help=field_help(PlanConfig, "prune_slack"))]
MaxSteps = Annotated[
    int | None,
    typer.Option(help=field_help(ExecuteConfig, "max_steps"), callback=at_least(0, "--max-steps")),
]
ReplanEvery = Annotated[
    int | None,
    typer.Option(help=field_help(ExecuteConfig, "replan_every"), callback=at_least(0, "--replan-every")),
]
Threshold = Annotated[
    float | None,
    typer.Option(help=field_help(ExecuteConfig, "threshold"), callback=at_least(0, "--threshold")),
]
Lookahead = Annotated[
    int | None,
    typer.Option(help=field_help(ExecuteConfig, "lookahead"), callback=at_least(0, "--lookahead")),
]
ReachMargin = Annotated[float | None, typer.Option(help=field_help(ExecuteConfig, "reach_margin"))]
AvoidStalled = Annotated[
    bool | None,
    typer.Option("--avoid-stalled/--no-avoid-stalled", help=field_help(ExecuteConfig, "avoid_stalled")),
]
AvoidAlike = Annotated[
    bool | None,
    typer.Option("--avoid-alike/--no-avoid-alike", help=field_help(ExecuteConfig, "avoid_alike")),
]


def check_weight(weight: str | None) -> None:
    if weight is not None and weight not in WEIGHTS:
        raise HtmError(f"unknown --weight {weight!r}; choose one of {', '.join(WEIGHTS)}")


def planning_settings(preset: str, domain: str, seed: int, **overrides: Any) -> PlanningSettings:
    """The preset's planning and execution settings for a domain; each override goes to the config that has
    the field."""
    check_weight(overrides.get("weight"))
    slack = overrides.get("prune_slack")
    if slack is not None and not 0 < slack <= 1:
        raise HtmError(f"--slack must lie in (0, 1], got {slack}")

    def config(cls: type[C]) -> C:
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        return preset_config(cls, preset, domain, **{k: v for k, v in overrides.items() if k in names})

    return PlanningSettings(
        hallucinate=config(HallucinateConfig),
        graph=config(GraphConfig),
        plan=config(PlanConfig),
        execute=config(ExecuteConfig),
        seed=seed,
    )


def domain_image(path: Path, role: str, domain: str, allow_stretch: bool = False) -> np.ndarray:
    return load_image(path, domain_spec(domain).image_size, role, allow_stretch)


def context_ood(nodes: ArtifactInfo, context: Path) -> dict[str, float] | None:
    """The nodes' out-of-distribution score of their context, warned about when it is unusual."""
    score = nodes.summary.get("context_ood")
    if score is None:
        progress.warn("the training dataset is not in the store; the context's OOD score is unknown")
    elif score["score"] > score["warn_above"]:
        progress.warn(
            f"context image {context} is unlike every training context (OOD score {score['score']:.2f}, "
            f"warned above {score['warn_above']:g}); the plan may be meaningless"
        )
    return score


def hallucinate_command(
    context: ImagePath,
    cvae: CvaeRef = None,
    samples: Samples = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
    allow_stretch: AllowStretchOpt = False,
) -> None:
    """Sample N images of possible states in a new context from the CVAE. Reads a `cvae` and the context
    image; writes a `nodes` artifact and a PNG contact sheet of the samples beside it."""
    session = Session.open(store, json_out, quiet)
    cvae_info = session.resolve(cvae, "cvae")
    image = domain_image(context, "context", cvae_info.domain, allow_stretch)
    config = preset_config(
        HallucinateConfig, preset, cvae_info.domain, n_samples=samples, precision=precision
    )
    from stages.hallucinate import hallucinate

    outcome = hallucinate(session.store, cvae_info, image, config, seed, device(device_name), force)
    sheet = outcome.info.path.with_suffix(".png")
    with h5py.File(outcome.info.path, "r") as f:
        save_png(sheet, contact_sheet(f["images"][()]))
    context_ood(outcome.info, context)
    session.emit(outcome, sheet=str(sheet))


def build_graph_command(
    nodes: NodesRef = None,
    frames: FramesRef = None,
    count: Annotated[
        int | None,
        typer.Option("--count", help="Frames drawn as the graph's nodes with --frames."),
    ] = None,
    connectivity: ConnectivityRef = None,
    weight: Weight = None,
    reject_implausible: RejectImplausible = None,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: Annotated[
        int, typer.Option("--seed", help="Which frames --frames draws; otherwise the graph is deterministic.")
    ] = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
) -> None:
    """Embed every node once and score all N x N transitions as one matrix product. Reads `nodes` (or
    `--frames DATASET`: --count frames drawn with --seed become the nodes) and a `connectivity` model;
    writes a `graph` artifact (embeddings, log scores, edge weights) and a PNG contact sheet of the samples
    it left out as implausible beside it."""
    session = Session.open(store, json_out, quiet)
    check_weight(weight)
    if frames is not None and nodes is not None:
        raise HtmError("pass either --nodes or --frames, not both")
    if frames is not None:
        nodes_info = frames_as_nodes(session, frames, connectivity, count, seed, preset, force)
    else:
        nodes_info = session.resolve(nodes, "nodes")
    model = session.resolve(connectivity, "connectivity", nodes_info.domain)
    config = preset_config(
        GraphConfig, preset, nodes_info.domain, weight=weight, reject_implausible=reject_implausible
    )
    from stages.build_graph import build_graph

    outcome = build_graph(session.store, nodes_info, model, config, device(device_name), force)
    session.emit(outcome, rejected_sheet=rejected_sheet(outcome.info.path, nodes_info.path))


def frames_as_nodes(
    session: Session,
    frames: str,
    connectivity: str | None,
    count: int | None,
    seed: int,
    preset: str,
    force: bool,
) -> ArtifactInfo:
    """A `nodes` artifact of dataset frames at the connectivity model's image size."""
    data = session.resolve(frames, "dataset")
    model = session.resolve(connectivity, "connectivity", data.domain)
    n = preset_config(HallucinateConfig, preset, data.domain, n_samples=count).n_samples
    from stages.frame_nodes import frame_nodes

    size = int(model.params["image_size"])
    return frame_nodes(session.store, data, n, seed, size, force).info


def rejected_sheet(graph_path: Path, nodes_path: Path) -> str | None:
    """A contact sheet of the samples left out of the graph, least plausible first, beside the graph."""
    with h5py.File(graph_path, "r") as f:
        kept, plausibility = f["kept"][()], f["plausibility"][()]
    rejected = np.setdiff1d(np.arange(len(plausibility)), kept)
    if not len(rejected):
        return None
    with h5py.File(nodes_path, "r") as f:
        images = f["images"][()]
    sheet = graph_path.with_name(f"{graph_path.stem}-rejected.png")
    save_png(sheet, contact_sheet(images[rejected[np.argsort(plausibility[rejected])]]))
    return str(sheet)


def plan_command(
    start: ImagePath,
    goal: ImagePath,
    context: Annotated[
        Path | None, typer.Option(help="A PNG or JPEG image of the new context (to hallucinate in).")
    ] = None,
    cvae: CvaeRef = None,
    frames: FramesRef = None,
    connectivity: ConnectivityRef = None,
    samples: Samples = None,
    weight: Weight = None,
    reject_implausible: RejectImplausible = None,
    prune: Prune = None,
    slack: Slack = None,
    out: Annotated[Path | None, typer.Option(help="Also copy the plan's PNG strip to this file.")] = None,
    gif: Annotated[
        bool, typer.Option("--gif", help="Also write the plan as an animated GIF beside it.")
    ] = False,
    store: StoreOpt = None,
    json_out: JsonOpt = False,
    force: ForceOpt = False,
    device_name: DeviceOpt = "auto",
    seed: SeedOpt = 0,
    preset: PresetOpt = "quick",
    quiet: QuietOpt = False,
    precision: PrecisionOpt = "auto",
    allow_stretch: AllowStretchOpt = False,
) -> None:
    """Plan from a start image to a goal image in the context shown by a context image: hallucinate, build
    the graph (both cached per context), add start and goal, search. Reads a `cvae` and a `connectivity`
    model (or, with `--frames DATASET`, plans over that dataset's frames and needs no context image);
    writes `nodes`, `graph` and `plan` artifacts and beside the plan a PNG strip of it and, for
    hallucinated nodes, a plan map (the context with every node's agent position as a dot, the plan as a
    line)."""
    session = Session.open(store, json_out, quiet)
    if frames is not None:
        data = session.resolve(frames, "dataset")
        domain, model = data.domain, session.resolve(connectivity, "connectivity", data.domain)
        models = Models(None, model, None, data)
    else:
        if context is None:
            raise HtmError("--context is needed to hallucinate nodes; pass it, or plan over --frames DATASET")
        cvae_info = session.resolve(cvae, "cvae")
        domain, model = cvae_info.domain, session.resolve(connectivity, "connectivity", cvae_info.domain)
        models = Models(cvae_info, model, None)
    roles = [("start", start), ("goal", goal)] + ([("context", context)] if context is not None else [])
    images = {role: domain_image(p, role, domain, allow_stretch) for role, p in roles}
    dev = device(device_name)
    settings = planning_settings(
        preset,
        domain,
        seed,
        n_samples=samples,
        weight=weight,
        reject_implausible=reject_implausible,
        prune=prune,
        prune_slack=slack,
        precision=resolve_precision(precision, dev.type),
    )
    from stages.plan import graph_for_task, plan_stage, strip_path, write_plan_gif

    nodes, graph = graph_for_task(session.store, models, images.get("context"), settings, dev, force)
    outcome = plan_stage(
        session.store,
        nodes.info,
        graph.info,
        model,
        images["start"],
        images["goal"],
        settings.plan,
        dev,
        force,
    )
    png = strip_path(outcome.info)
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(png, out)
    extra: dict[str, object] = {
        "strip": str(png),
        "nodes": nodes.info.id,
        "graph": graph.info.id,
    }
    if context is not None:
        extra["context_ood"] = context_ood(nodes.info, context)
        from stages.plan_map import write_plan_map

        extra["map"] = str(write_plan_map(outcome.info.path, nodes.info.path, graph.info.path))
    if gif:
        extra["gif"] = str(write_plan_gif(outcome.info))
    session.emit(outcome, **extra)


def execute_command(
    task: Annotated[Path, typer.Option(help="Task file: one JSON task, or one JSON object per line.")],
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
    """Plan and follow the plan in the simulator, closed loop: the inverse model drives towards the waypoint,
    which advances as the energy model judges it reached; replans every r steps and when stuck. Reads the
    three models; writes an `execution` artifact, an MP4 of each trajectory and a PNG of its first plan."""
    session = Session.open(store, json_out, quiet)
    dev = device(device_name)
    tasks = read_tasks(task)
    models = resolve_models(session, cvae, connectivity, inverse, tasks[0].domain, frames)
    settings = planning_settings(
        preset,
        tasks[0].domain,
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
    from stages.execute import execute, media_paths

    outcome = execute(session.store, tasks, models, settings, dev, force)
    video, plan_png = media_paths(outcome.info, 0)
    session.emit(outcome, video=video, plan_strip=plan_png)


def resolve_models(
    session: Session,
    cvae: str | None,
    connectivity: str | None,
    inverse: str | None,
    domain: str,
    frames: str | None = None,
) -> Models:
    """The three models; a domain that plans over dataset frames (or `--frames`) takes no CVAE."""
    model = session.resolve(connectivity, "connectivity", domain)
    inverse_info = session.resolve(inverse, "inverse", domain)
    if frames is None and not (domain_spec(domain).nodes_from_frames and cvae is None):
        return Models(session.resolve(cvae, "cvae", domain), model, inverse_info)
    return Models(None, model, inverse_info, frames_dataset(session, frames, model))


def frames_dataset(session: Session, frames: str | None, connectivity: ArtifactInfo) -> ArtifactInfo:
    """The dataset named by `--frames`, else the one the connectivity model was trained on."""
    if frames is not None:
        return session.resolve(frames, "dataset", connectivity.domain)
    key = connectivity.inputs.get("dataset", {}).get("key", "")
    found = session.store.find("dataset", key)
    if found is None:
        raise HtmError(
            f"the dataset that {connectivity.id} was trained on is not in {session.store.root}; "
            "pass --frames DATASET"
        )
    progress.log(f"using the frames of {found.id}, the connectivity model's dataset")
    return found
