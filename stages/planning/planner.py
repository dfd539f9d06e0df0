"""A built graph in memory and the planner that adds start and goal to it and searches it."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import Protocol

import h5py
import numpy as np
import torch
from scipy.special import logsumexp

from artifacts.store import ArtifactInfo
from stages.core.config import PlanConfig
from stages.nets.connectivity import Connectivity
from stages.nets.load import load_connectivity
from stages.planning.build_graph import embed, read_nodes
from stages.planning.search import normalised_log_scores, shortest_path


@dataclass
class Graph:
    """A built graph in memory: hallucinated node images, their embeddings and pairwise log scores."""

    images: np.ndarray
    context: np.ndarray
    embeddings: torch.Tensor
    log_scores: np.ndarray

    @classmethod
    @torch.no_grad()
    def load(
        cls, graph_info: ArtifactInfo, nodes_info: ArtifactInfo, model: Connectivity, device: torch.device
    ) -> Graph:
        """The graph's nodes and embeddings, and their pairwise log scores by `model` (the graph's
        connectivity model), computed as `build-graph` computed them before they were left out of it."""
        images, context = read_nodes(nodes_info)
        with h5py.File(graph_info.path, "r") as f:
            z = torch.from_numpy(f["embeddings"][()]).to(device)
            kept = f["kept"][()]
        return cls(images[kept], context, z, model.log_scores(z, z).cpu().numpy())


@dataclass(frozen=True)
class VisualPlan:
    images: np.ndarray
    """uint8 (T, h, w, 3): start, waypoints, goal."""
    nodes: list[int]
    """Indices into the graph's nodes; len(graph) is the start and len(graph) + 1 the goal."""
    embeddings: torch.Tensor
    threshold: float
    cost: float


class NodeImages(Protocol):
    @property
    def images(self) -> np.ndarray: ...


class GraphPlanner(Protocol):
    """What the controller asks of a planner: a plan, how an observation links to it, and look-alikes of a
    node; `Planner` over a dense graph, `MemoryPlanner` over a dataset's memory graph."""

    @property
    def size(self) -> int: ...

    @property
    def graph(self) -> NodeImages: ...

    def embed(self, images: np.ndarray) -> torch.Tensor: ...

    def plan(self, start: np.ndarray, goal: np.ndarray, avoid: Collection[int] = ()) -> VisualPlan: ...

    def log_p_to_plan(self, z_obs: torch.Tensor, plan: VisualPlan) -> np.ndarray: ...

    def alike(self, node: int, threshold: float) -> list[int]: ...

    def with_nodes(self, images: np.ndarray) -> tuple[GraphPlanner, int]: ...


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
    def links(
        self, z: torch.Tensor, first: np.ndarray, second: np.ndarray
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """log f(first -> each of z) and log f(each of z -> second), for embeddings z of candidate nodes."""
        ends = self.embed(np.stack([first, second]))
        return self.model.log_scores(ends[:1], z)[0], self.model.log_scores(z, ends[1:])[:, 0]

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
        config = self.config
        path = shortest_path(
            log_scores, m - 2, m - 1, self.weight, config.prune, config.prune_slack, config.edge_power
        )
        nodes = [int(usable[i]) for i in path.nodes]
        ends = {n: start, n + 1: goal}
        images = np.stack([ends[i] if i in ends else self.graph.images[i] for i in nodes])
        return VisualPlan(images, nodes, z[nodes], path.threshold, path.cost)

    @torch.no_grad()
    def with_nodes(self, images: np.ndarray) -> tuple[Planner, int]:
        """A planner over this graph with those of `images` that the plausibility head passes appended
        after its nodes (every node keeps its index), and how many were appended."""
        z = self.embed(images)
        passed = self.model.plausibility(z) >= self.model.plausibility_floor
        z = z[passed]
        embeddings = torch.cat([self.graph.embeddings, z])
        graph = Graph(
            np.concatenate([self.graph.images, images[passed.cpu().numpy()]]),
            self.graph.context,
            embeddings,
            self.model.log_scores(embeddings, embeddings).cpu().numpy(),
        )
        return Planner(graph, self.model, self.weight, self.config, self.device), len(z)

    @torch.no_grad()
    def log_p_to_plan(self, z_obs: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        """log p(o -> plan[m]) for every plan image, normalised over the graph's nodes and the plan."""
        to_nodes = self.model.log_scores(z_obs[None], self.graph.embeddings)[0]
        to_plan = self.model.log_scores(z_obs[None], plan.embeddings)[0]
        row = torch.cat([to_nodes, to_plan[-1:]]).double().cpu().numpy()
        return to_plan.double().cpu().numpy() - float(logsumexp(row))


def make_planner(
    nodes: ArtifactInfo,
    graph: ArtifactInfo,
    connectivity_info: ArtifactInfo,
    config: PlanConfig,
    device: torch.device,
) -> Planner:
    model = load_connectivity(connectivity_info, device)
    weight = graph.params["weight"]
    return Planner(Graph.load(graph, nodes, model, device), model, weight, config, device)
