"""The graph of a task's context (hallucinated or dataset-frame nodes, and edges), as cached artifacts."""

from __future__ import annotations

import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages.core.config import GraphConfig, HallucinateConfig
from stages.core.runner import StageOutcome
from stages.planning.build_graph import build_graph
from stages.planning.frame_nodes import frame_nodes
from stages.planning.hallucinate import hallucinate
from stages.settings.specs import Models, PlanningSettings


def prepare_graph(
    store: Store,
    cvae_info: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    context_image: np.ndarray,
    hallucinate_config: HallucinateConfig,
    graph_config: GraphConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
    scene_image: np.ndarray | None = None,
) -> tuple[StageOutcome, StageOutcome]:
    """The nodes and graph artifacts for a context, computed once and then reused (``scene_image``: see
    `hallucinate`)."""
    nodes = hallucinate(store, cvae_info, context_image, hallucinate_config, seed, device, force, scene_image)
    graph = build_graph(store, nodes.info, connectivity_info, graph_config, device, force)
    return nodes, graph


def prepare_frame_graph(
    store: Store,
    dataset: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    count: int,
    graph_config: GraphConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
) -> tuple[StageOutcome, StageOutcome]:
    """The nodes (``count`` dataset frames) and graph artifacts of a domain with one environment."""
    size = int(connectivity_info.params["image_size"])
    nodes = frame_nodes(store, dataset, count, seed, size, force)
    graph = build_graph(store, nodes.info, connectivity_info, graph_config, device, force)
    return nodes, graph


def graph_for_task(
    store: Store,
    models: Models,
    context_image: np.ndarray | None,
    settings: PlanningSettings,
    device: torch.device,
    force: bool = False,
    start_image: np.ndarray | None = None,
) -> tuple[StageOutcome, StageOutcome]:
    """Nodes and graph for planning: hallucinations of the context by the models' CVAE (of the start image
    by a CVAE conditioned on first frames), or (without one) frames of the models' dataset."""
    if models.cvae is None:
        if models.frames is None:
            raise HtmError("planning without a CVAE needs dataset frames as nodes; pass --frames DATASET")
        count = settings.hallucinate.n_samples
        return prepare_frame_graph(
            store, models.frames, models.connectivity, count, settings.graph, settings.seed, device, force
        )
    if context_image is None:
        raise HtmError("hallucinating nodes needs a context image; pass --context")
    condition, scene = hallucination_images(models.cvae, context_image, start_image)
    return prepare_graph(
        store,
        models.cvae,
        models.connectivity,
        condition,
        settings.hallucinate,
        settings.graph,
        settings.seed,
        device,
        force,
        scene,
    )


def conditioned_on_start(cvae: ArtifactInfo) -> bool:
    """Whether a CVAE was trained on the first frames of its trajectories (it then hallucinates from a
    task's start image)."""
    return cvae.params.get("condition") == "first-frame"


def hallucination_images(
    cvae: ArtifactInfo, context_image: np.ndarray, start_image: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The image the CVAE is conditioned on, and the scene its nodes belong to when that differs (the
    context image, for a CVAE that hallucinates from the start image)."""
    if not conditioned_on_start(cvae):
        return context_image, None
    if start_image is None:
        raise HtmError(f"{cvae.id} hallucinates from the start image; pass --start")
    return start_image, context_image
