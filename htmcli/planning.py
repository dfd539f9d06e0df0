"""`htm hallucinate`, `htm build-graph`, `htm plan` and `htm execute`."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TypeVar

import h5py
import numpy as np
import typer

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from htmcli.fields import STAGE, Common, ConfigOption, Overrides, config_options, fields_of, with_options
from htmcli.options import AllowStretchOpt, ConnectivityRef, CvaeRef, FramesRef, InverseRef, NodesRef
from htmcli.session import Session
from stages.core import progress
from stages.core.config import (
    MEMORY_SHORTCUTS,
    REENCODINGS,
    TURN_TARGETS,
    ExecuteConfig,
    GraphConfig,
    HallucinateConfig,
    PlanConfig,
)
from stages.core.precision import resolve as resolve_precision
from stages.core.runner import StageOutcome
from stages.data.images import contact_sheet, load_image, save_png
from stages.data.tasks import read_tasks
from stages.domains import domain_spec
from stages.planning.search import WEIGHTS
from stages.settings.presets import preset_config
from stages.settings.specs import Models, PlanningSettings

if TYPE_CHECKING:
    import torch

C = TypeVar("C")
ImagePath = Annotated[Path, typer.Option(help="A PNG or JPEG image.")]
StartForCvae = Annotated[
    Path | None,
    typer.Option(
        "--start", help="The start image, for a CVAE trained with --condition first-frame (a PNG or JPEG)."
    ),
]
SAMPLES = ConfigOption(HallucinateConfig, "n_samples", 1, flag="--samples")
REENCODE = ConfigOption(HallucinateConfig, "reencode")
GRAPH_OPTIONS = (
    ConfigOption(GraphConfig, "weight"),
    ConfigOption(GraphConfig, "reject_implausible", flag="--reject-implausible/--keep-implausible"),
)
MEMORY_OPTIONS = (
    ConfigOption(GraphConfig, "memory", flag="--memory/--no-memory"),
    ConfigOption(GraphConfig, "memory_k", 1),
    ConfigOption(GraphConfig, "memory_shortcuts"),
    ConfigOption(GraphConfig, "memory_candidates", 0),
    ConfigOption(GraphConfig, "memory_within_kind", flag="--memory-within-kind/--memory-across-kinds"),
    ConfigOption(GraphConfig, "join_k", 1),
)
PLAN_OPTIONS = (
    SAMPLES,
    REENCODE,
    *GRAPH_OPTIONS,
    *MEMORY_OPTIONS,
    ConfigOption(PlanConfig, "prune"),
    ConfigOption(PlanConfig, "prune_slack", flag="--slack"),
    ConfigOption(PlanConfig, "edge_power", 1),
)
EXECUTE_OPTIONS = (
    *PLAN_OPTIONS,
    *config_options(
        ExecuteConfig,
        max_steps=0,
        replan_every=0,
        threshold=0,
        lookahead=0,
        reach_margin=None,
        avoid_stalled=None,
        avoid_alike=None,
        densify_after=0,
        freeze_steps=0,
        refine_nodes=0,
        refine_draws=0,
        task_nodes=0,
        hold_way=None,
    ),
    ConfigOption(ExecuteConfig, "densify_factor", 1, strictly=True),
    ConfigOption(ExecuteConfig, "refine_spread", 0),
    ConfigOption(ExecuteConfig, "turn_to"),
)


def check_choice(flag: str, value: str | None, choices: tuple[str, ...]) -> None:
    """One line naming the choices when an option's value is not among them."""
    if value is not None and value not in choices:
        raise HtmError(f"unknown {flag} {value!r}; choose one of {', '.join(choices)}")


def check_weight(weight: str | None) -> None:
    check_choice("--weight", weight, WEIGHTS)


def planning_settings(
    common: Common, domain: str, overrides: Overrides, device_type: str
) -> PlanningSettings:
    """The preset's planning and execution settings for a domain, at the precision chosen for the device;
    each override goes to the config that has the field."""
    values = {**overrides, "precision": resolve_precision(common.precision, device_type)}
    check_weight(values.get("weight"))
    check_choice("--reencode", values.get("reencode"), REENCODINGS)
    check_choice("--turn-to", values.get("turn_to"), TURN_TARGETS)
    check_choice("--memory-shortcuts", values.get("memory_shortcuts"), MEMORY_SHORTCUTS)
    slack = values.get("prune_slack")
    if slack is not None and not 0 < slack <= 1:
        raise HtmError(f"--slack must lie in (0, 1], got {slack}")

    def config(cls: type[C]) -> C:
        return preset_config(cls, common.preset, domain, **fields_of(cls, values))

    return PlanningSettings(
        hallucinate=config(HallucinateConfig),
        graph=config(GraphConfig),
        plan=config(PlanConfig),
        execute=config(ExecuteConfig),
        seed=common.seed,
    )


def domain_image(path: Path, role: str, domain: str, allow_stretch: bool = False) -> np.ndarray:
    return load_image(path, domain_spec(domain).image_size, role, allow_stretch)


def context_ood(nodes: ArtifactInfo, context: Path) -> dict[str, float] | None:
    """The nodes' out-of-distribution score of their context, warned about when it is unusual (none for
    nodes hallucinated from a start image: there is no set of training contexts to compare it with)."""
    score = nodes.summary.get("context_ood")
    if nodes.summary.get("conditioned_on") == "start":
        return None
    if score is None:
        progress.warn("the training dataset is not in the store; the context's OOD score is unknown")
    elif score["score"] > score["warn_above"]:
        progress.warn(
            f"context image {context} is unlike every training context (OOD score {score['score']:.2f}, "
            f"warned above {score['warn_above']:g}); the plan may be meaningless"
        )
    return score


@with_options(STAGE, (SAMPLES, REENCODE))
def hallucinate_command(
    context: ImagePath,
    cvae: CvaeRef = None,
    *,
    overrides: Overrides,
    common: Common,
    allow_stretch: AllowStretchOpt = False,
    start: StartForCvae = None,
) -> None:
    """Sample N images of possible states in a new context from the CVAE. Reads a `cvae` and the context
    image; writes a `nodes` artifact and a PNG contact sheet of the samples beside it."""
    check_choice("--reencode", overrides.get("reencode"), REENCODINGS)
    session = common.session()
    cvae_info = session.resolve(cvae, "cvae")
    from stages.planning.task_graph import conditioned_on_start, hallucination_images

    if start is not None and not conditioned_on_start(cvae_info):
        raise HtmError(f"{cvae_info.id} hallucinates from the context alone; leave out --start")
    image = domain_image(context, "context", cvae_info.domain, allow_stretch)
    start_image = None if start is None else domain_image(start, "start", cvae_info.domain, allow_stretch)
    condition, scene = hallucination_images(cvae_info, image, start_image)
    config = preset_config(
        HallucinateConfig, common.preset, cvae_info.domain, **overrides, precision=common.precision
    )
    from stages.planning.hallucinate import hallucinate

    dev = common.device()
    outcome = hallucinate(session.store, cvae_info, condition, config, common.seed, dev, common.force, scene)
    sheet = outcome.info.path.with_suffix(".png")
    with h5py.File(outcome.info.path, "r") as f:
        save_png(sheet, contact_sheet(f["images"][()]))
    context_ood(outcome.info, context)
    session.emit(outcome, sheet=str(sheet))


@with_options(
    ("store", "json_out", "force", "device_name", "seed", "preset", "quiet"),
    GRAPH_OPTIONS,
    help_for={"seed": "Which frames --frames draws; otherwise the graph is deterministic."},
)
def build_graph_command(
    nodes: NodesRef = None,
    frames: FramesRef = None,
    count: Annotated[
        int | None,
        typer.Option("--count", help="Frames drawn as the graph's nodes with --frames."),
    ] = None,
    connectivity: ConnectivityRef = None,
    *,
    overrides: Overrides,
    common: Common,
) -> None:
    """Embed every node once and score all N x N transitions as one matrix product. Reads `nodes` (or
    `--frames DATASET`: --count frames drawn with --seed become the nodes) and a `connectivity` model;
    writes a `graph` artifact (embeddings, log scores, edge weights) and a PNG contact sheet of the samples
    it left out as implausible beside it."""
    session = common.session()
    check_weight(overrides["weight"])
    if frames is not None and nodes is not None:
        raise HtmError("pass either --nodes or --frames, not both")
    if frames is not None:
        nodes_info = frames_as_nodes(session, frames, connectivity, count, common)
    else:
        nodes_info = session.resolve(nodes, "nodes")
    model = session.resolve(connectivity, "connectivity", nodes_info.domain)
    config = preset_config(GraphConfig, common.preset, nodes_info.domain, **overrides)
    from stages.planning.build_graph import build_graph

    outcome = build_graph(session.store, nodes_info, model, config, common.device(), common.force)
    session.emit(outcome, rejected_sheet=rejected_sheet(outcome.info.path, nodes_info.path))


def frames_as_nodes(
    session: Session,
    frames: str,
    connectivity: str | None,
    count: int | None,
    common: Common,
) -> ArtifactInfo:
    """A `nodes` artifact of dataset frames, drawn with the seed, at the connectivity model's image size."""
    data = session.resolve(frames, "dataset")
    model = session.resolve(connectivity, "connectivity", data.domain)
    n = preset_config(HallucinateConfig, common.preset, data.domain, n_samples=count).n_samples
    from stages.planning.frame_nodes import frame_nodes

    size = int(model.params["image_size"])
    return frame_nodes(session.store, data, n, common.seed, size, common.force).info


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


@with_options(STAGE, PLAN_OPTIONS)
def plan_command(
    start: ImagePath,
    goal: ImagePath,
    context: Annotated[
        Path | None, typer.Option(help="A PNG or JPEG image of the new context (to hallucinate in).")
    ] = None,
    cvae: CvaeRef = None,
    frames: FramesRef = None,
    connectivity: ConnectivityRef = None,
    *,
    overrides: Overrides,
    out: Annotated[Path | None, typer.Option(help="Also copy the plan's PNG strip to this file.")] = None,
    gif: Annotated[
        bool, typer.Option("--gif", help="Also write the plan as an animated GIF beside it.")
    ] = False,
    common: Common,
    allow_stretch: AllowStretchOpt = False,
) -> None:
    """Plan from a start image to a goal image in the context shown by a context image: hallucinate, build
    the graph (both cached per context), add start and goal, search. Reads a `cvae` and a `connectivity`
    model (or, with `--frames DATASET`, plans over that dataset's frames and needs no context image);
    writes `nodes`, `graph` and `plan` artifacts and beside the plan a PNG strip of it and, for
    hallucinated nodes, a plan map (the context with every node's agent position as a dot, the plan as a
    line)."""
    session = common.session()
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
    dev = common.device()
    settings = planning_settings(common, domain, overrides, dev.type)
    from stages.planning.plan import plan_stage, strip_path, write_plan_gif
    from stages.planning.task_graph import graph_for_task

    if settings.graph.memory:
        if frames is None:
            raise HtmError("--memory plans over a dataset's frames; pass --frames DATASET")
        memory_plan = plan_on_memory(session.store, models, settings, images, dev, common.force)
        session.emit(memory_plan, strip=str(strip_path(memory_plan.info)))
        return
    nodes, graph = graph_for_task(
        session.store, models, images.get("context"), settings, dev, common.force, images["start"]
    )
    outcome = plan_stage(
        session.store,
        nodes.info,
        graph.info,
        model,
        images["start"],
        images["goal"],
        settings.plan,
        dev,
        common.force,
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
        from stages.evaluation.plan_map import write_plan_map

        extra["map"] = str(write_plan_map(domain, outcome.info.path, nodes.info.path, graph.info.path))
    if gif:
        extra["gif"] = str(write_plan_gif(outcome.info))
    session.emit(outcome, **extra)


def plan_on_memory(
    store: Store,
    models: Models,
    settings: PlanningSettings,
    images: dict[str, np.ndarray],
    device: torch.device,
    force: bool,
) -> StageOutcome:
    """A plan over the memory graph of the models' dataset (built once, a `memory` artifact)."""
    from stages.core.params import as_params
    from stages.planning.memory_planner import memory_planner
    from stages.planning.plan import PlanEnds, plan_with

    planner, memory = memory_planner(store, models, settings, device)
    params = {"graph": as_params(settings.graph), "plan": as_params(settings.plan)}
    inputs = {"memory": memory, "connectivity": models.connectivity}
    ends = PlanEnds(images["start"], images["goal"], planner.memory.context)
    return plan_with(store, planner, inputs, params, ends, force)


@with_options(STAGE, EXECUTE_OPTIONS)
def execute_command(
    task: Annotated[Path, typer.Option(help="Task file: one JSON task, or one JSON object per line.")],
    cvae: CvaeRef = None,
    connectivity: ConnectivityRef = None,
    inverse: InverseRef = None,
    frames: FramesRef = None,
    *,
    overrides: Overrides,
    common: Common,
) -> None:
    """Plan and follow the plan in the simulator, closed loop: the inverse model drives towards the waypoint,
    which advances as the energy model judges it reached; replans every r steps and when stuck. Reads the
    three models; writes an `execution` artifact, an MP4 of each trajectory and a PNG of its first plan."""
    session = common.session()
    dev = common.device()
    tasks = read_tasks(task)
    models = resolve_models(session, cvae, connectivity, inverse, tasks[0].domain, frames)
    settings = planning_settings(common, tasks[0].domain, overrides, dev.type)
    from stages.control.execute import execute, media_paths

    outcome = execute(session.store, tasks, models, settings, dev, common.force)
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
