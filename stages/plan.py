"""`htm plan`: a visual plan from start to goal through the graph of hallucinations of a new context."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import torch
from scipy.special import logsumexp

from artifacts.errors import HtmError
from artifacts.h5io import write_array, write_images
from artifacts.keys import array_digest
from artifacts.store import ArtifactInfo, Store
from stages.build_graph import build_graph, embed, read_nodes
from stages.config import GraphConfig, HallucinateConfig, PlanConfig, as_params
from stages.domains import domain_spec
from stages.frame_nodes import frame_nodes
from stages.hallucinate import hallucinate
from stages.images import display_size, resize, save_gif, save_png, strip
from stages.models import load_connectivity
from stages.nets import Connectivity
from stages.planning import normalised_log_scores, shortest_path
from stages.runner import StageOutcome, StageSpec, Work, Writer, run_stage
from stages.specs import Models, PlanningSettings

VERSION = 1


@dataclass
class Graph:
    """A built graph in memory: hallucinated node images, their embeddings and pairwise log scores."""

    images: np.ndarray
    context: np.ndarray
    embeddings: torch.Tensor
    log_scores: np.ndarray

    @classmethod
    def load(cls, graph_info: ArtifactInfo, nodes_info: ArtifactInfo, device: torch.device) -> Graph:
        images, context = read_nodes(nodes_info)
        with h5py.File(graph_info.path, "r") as f:
            z = torch.from_numpy(f["embeddings"][()]).to(device)
            log_scores = f["log_scores"][()]
            kept = f["kept"][()]
        return cls(images[kept], context, z, log_scores)


@dataclass(frozen=True)
class VisualPlan:
    images: np.ndarray
    """uint8 (T, h, w, 3): start, waypoints, goal."""
    nodes: list[int]
    """Indices into the graph's nodes; len(graph) is the start and len(graph) + 1 the goal."""
    embeddings: torch.Tensor
    threshold: float
    cost: float


class Planner:
    """Adds start and goal to a graph and searches it; also scores how an observation relates to the plan."""

    def __init__(
        self, graph: Graph, model: Connectivity, weight: str, config: PlanConfig, device: torch.device
    ):
        self.graph, self.model, self.weight, self.config, self.device = graph, model, weight, config, device
        self._log_p: np.ndarray | None = None

    @property
    def size(self) -> int:
        return len(self.graph.images)

    def alike(self, node: int, threshold: float) -> list[int]:
        """`node` and every graph node linked to it both ways with log p >= threshold."""
        if self._log_p is None:
            self._log_p = normalised_log_scores(self.graph.log_scores)
        linked = (self._log_p[node] >= threshold) & (self._log_p[:, node] >= threshold)
        linked[node] = True
        return [int(i) for i in np.nonzero(linked)[0]]

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return embed(self.model, images, self.graph.context, self.device)

    @torch.no_grad()
    def plan(self, start: np.ndarray, goal: np.ndarray, avoid: Collection[int] = ()) -> VisualPlan:
        """The shortest path from start to goal, never through the graph nodes in `avoid`."""
        extra = self.embed(np.stack([start, goal]))
        z = torch.cat([self.graph.embeddings, extra])
        n = self.size
        log_scores = np.empty((n + 2, n + 2), np.float64)
        log_scores[:n, :n] = self.graph.log_scores
        log_scores[n:, :] = self.model.log_scores(extra, z).cpu().numpy()
        log_scores[:n, n:] = self.model.log_scores(self.graph.embeddings, extra).cpu().numpy()
        usable = np.setdiff1d(np.arange(n + 2), np.fromiter(avoid, np.int64, len(avoid)))
        if len(usable) < n + 2:
            log_scores = log_scores[np.ix_(usable, usable)]
        m = len(usable)
        path = shortest_path(
            log_scores, m - 2, m - 1, self.weight, self.config.prune, self.config.prune_slack
        )
        nodes = [int(usable[i]) for i in path.nodes]
        all_images = np.concatenate([self.graph.images, start[None], goal[None]])
        return VisualPlan(all_images[nodes], nodes, z[nodes], path.threshold, path.cost)

    @torch.no_grad()
    def log_p_to_plan(self, z_obs: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        """log p(o -> plan[m]) for every plan image, normalised over the graph's nodes and the plan."""
        to_nodes = self.model.log_scores(z_obs[None], self.graph.embeddings)[0]
        to_plan = self.model.log_scores(z_obs[None], plan.embeddings)[0]
        row = torch.cat([to_nodes, to_plan[-1:]]).double().cpu().numpy()
        return to_plan.double().cpu().numpy() - float(logsumexp(row))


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
) -> tuple[StageOutcome, StageOutcome]:
    """The nodes and graph artifacts for a context, computed once and then reused."""
    nodes = hallucinate(store, cvae_info, context_image, hallucinate_config, seed, device, force)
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
) -> tuple[StageOutcome, StageOutcome]:
    """Nodes and graph for planning: hallucinations of the context by the models' CVAE, or (without one)
    frames of the models' dataset."""
    if models.cvae is None:
        if models.frames is None:
            raise HtmError("planning without a CVAE needs dataset frames as nodes; pass --frames DATASET")
        count = settings.hallucinate.n_samples
        return prepare_frame_graph(
            store, models.frames, models.connectivity, count, settings.graph, settings.seed, device, force
        )
    if context_image is None:
        raise HtmError("hallucinating nodes needs a context image; pass --context")
    return prepare_graph(
        store,
        models.cvae,
        models.connectivity,
        context_image,
        settings.hallucinate,
        settings.graph,
        settings.seed,
        device,
        force,
    )


def make_planner(
    nodes: ArtifactInfo,
    graph: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    config: PlanConfig,
    device: torch.device,
) -> Planner:
    model = load_connectivity(connectivity_info, device)
    weight = graph.params["weight"]
    return Planner(Graph.load(graph, nodes, device), model, weight, config, device)


def strip_path(info: ArtifactInfo) -> Path:
    return info.path.with_suffix(".png")


def plan_stage(
    store: Store,
    nodes: ArtifactInfo,
    graph: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    start: np.ndarray,
    goal: np.ndarray,
    config: PlanConfig,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    planner = make_planner(nodes, graph, connectivity_info, config, device)
    size = planner.graph.images.shape[1]
    start_small, goal_small = resize(start, size), resize(goal, size)
    spec = StageSpec(
        "plan",
        "plan",
        VERSION,
        as_params(config),
        {"graph": graph, "nodes": nodes, "connectivity": connectivity_info},
        graph.domain,
        extra_keys={"start": array_digest(start_small), "goal": array_digest(goal_small)},
    )

    def compute(work: Work) -> Writer:
        plan = planner.plan(start_small, goal_small)
        work.summary = {
            "length": len(plan.nodes),
            "cost": round(plan.cost, 4),
            "threshold": round(plan.threshold, 4),
        }

        def write(f: h5py.File) -> None:
            write_images(f, "images", plan.images)
            write_array(f, "nodes", np.array(plan.nodes))
            write_images(f, "context", planner.graph.context[None])
            f.attrs["threshold"] = plan.threshold
            f.attrs["cost"] = plan.cost

        return write

    outcome = run_stage(store, spec, compute, force=force)
    png = strip_path(outcome.info)
    if force or not png.exists():
        with h5py.File(outcome.info.path, "r") as f:
            save_png(png, strip(display_size(f["images"][()], domain_spec(graph.domain).image_size)))
    return outcome


def write_plan_gif(info: ArtifactInfo) -> Path:
    path = info.path.with_suffix(".gif")
    with h5py.File(info.path, "r") as f:
        save_gif(path, f["images"][()])
    return path
