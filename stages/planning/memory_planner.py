"""The planner over a memory graph: what `Planner` offers the controller (plan, links to a plan, look-alikes)
over every frame of a dataset, with the start and goal joined through their own strongest links."""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass

import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages.core.config import GraphConfig, PlanConfig
from stages.nets.connectivity import Connectivity
from stages.nets.load import load_connectivity
from stages.planning.build_graph import embed
from stages.planning.build_memory import Memory, build_memory, read_frames
from stages.planning.memory_search import MEMORY_WEIGHTS, Joins, SparseGraph, memory_path
from stages.planning.planner import VisualPlan
from stages.settings.specs import Models, PlanningSettings

FrameSource = Callable[[np.ndarray], np.ndarray]
"""uint8 (len(flat), h, w, 3): the frames at flat indices of the memory's grid, at the model's size."""

MAP_NODES = 1000
"""Frames shown as the graph's nodes on a plan map (a memory graph's every frame would be too many)."""


@dataclass(frozen=True)
class NodeSample:
    """Stands for a memory graph's nodes where a picture of them is drawn: an even sample of its frames."""

    images: np.ndarray


def _top(values: np.ndarray, k: int) -> np.ndarray:
    k = min(k, len(values))
    return np.argpartition(-values, k - 1)[:k] if k else np.zeros(0, np.int64)


def _logsumexp(values: np.ndarray) -> float:
    top = float(values.max())
    return top + float(np.log(np.exp(values - top).sum()))


class MemoryPlanner:
    """Plans over a memory graph; node i < size is frame i of the dataset, size the start, size + 1 the
    goal."""

    def __init__(
        self,
        memory: Memory,
        frames: FrameSource,
        model: Connectivity,
        graph_config: GraphConfig,
        plan_config: PlanConfig,
        device: torch.device,
    ):
        self.memory, self.frames, self.model, self.device = memory, frames, model, device
        self.config, self.graph_config, self.weight = plan_config, graph_config, graph_config.weight
        self.z = torch.from_numpy(memory.embeddings).to(device).float()
        self.zw = self.z @ model.W.detach().float().T
        self.normaliser = memory.edges.normaliser
        self.sparse = SparseGraph.of(memory.edges)
        self.graph = NodeSample(
            self.frames(np.linspace(0, self.size - 1, min(MAP_NODES, self.size)).astype(int))
        )

    @property
    def size(self) -> int:
        return len(self.memory.embeddings)

    def embed(self, images: np.ndarray) -> torch.Tensor:
        return embed(self.model, images, self.memory.context, self.device)

    def _from(self, e: torch.Tensor) -> np.ndarray:
        """log f(e -> frame j) for every frame."""
        return ((e.float() @ self.model.W.detach().float().T) @ self.z.T).double().cpu().numpy()

    def _to(self, e: torch.Tensor) -> np.ndarray:
        """log p(frame j -> e), each frame's normaliser grown by the new node."""
        raw = (self.zw @ e.float()).double().cpu().numpy()
        return raw - np.logaddexp(self.normaliser, raw)

    def _joined(self, forward: np.ndarray, backward: np.ndarray) -> np.ndarray:
        """The join_k frames with the strongest ``forward`` links, and with a both-ways memory the join_k
        with the strongest links both ways."""
        k = self.graph_config.join_k
        chosen = [_top(forward, k)]
        if self.graph_config.memory_shortcuts == "both-ways":
            chosen.append(_top(np.minimum(forward, backward), k))
        return np.unique(np.concatenate(chosen))

    def joins(self, z_start: torch.Tensor, z_goal: torch.Tensor, avoid: np.ndarray) -> Joins:
        from_start = self._from(z_start)
        direct = float(self.model.log_scores(z_start[None], z_goal[None])[0, 0])
        start_norm = _logsumexp(np.append(from_start, direct))
        start_log_p = from_start - start_norm
        to_goal = self._to(z_goal)
        from_goal = self._from(z_goal)
        from_goal_log_p = from_goal - _logsumexp(from_goal)
        start_log_p[avoid], to_goal[avoid] = -np.inf, -np.inf
        start_to = self._joined(start_log_p, self._to(z_start))
        goal_from = self._joined(to_goal, from_goal_log_p)
        to_goal_raw = (
            (self.zw[torch.from_numpy(goal_from).to(self.device)] @ z_goal.float()).double().cpu().numpy()
        )
        return Joins(
            start_to,
            start_log_p[start_to],
            goal_from,
            to_goal[goal_from],
            direct - start_norm,
            from_start[start_to],
            to_goal_raw,
            direct,
        )

    @torch.no_grad()
    def plan(self, start: np.ndarray, goal: np.ndarray, avoid: Collection[int] = ()) -> VisualPlan:
        """The cheapest path from start to goal over the memory, never through the frames in `avoid`."""
        return self.plan_embedded(self.embed(np.stack([start, goal])), start, goal, avoid)

    @torch.no_grad()
    def plan_embedded(
        self, ends: torch.Tensor, start: np.ndarray, goal: np.ndarray, avoid: Collection[int] = ()
    ) -> VisualPlan:
        """`plan` with the start's and the goal's embeddings (2, d) given."""
        avoided = np.zeros(self.size, bool)
        avoided[[i for i in avoid if i < self.size]] = True
        config = self.config
        path = memory_path(
            self.sparse,
            self.joins(ends[0], ends[1], avoided),
            avoided,
            self.weight,
            config.prune,
            config.prune_slack,
            config.edge_power,
        )
        n = self.size
        inner = np.array([i for i in path.nodes if i < n], np.int64)
        images = np.concatenate([start[None], self.frames(inner), goal[None]])
        z = torch.cat([ends[:1], self.z[torch.from_numpy(inner).to(self.device)], ends[1:]])
        return VisualPlan(images, list(path.nodes), z, path.threshold, path.cost)

    @torch.no_grad()
    def log_p_to_plan(self, z_obs: torch.Tensor, plan: VisualPlan) -> np.ndarray:
        """log p(o -> plan[m]) for every plan image, normalised over the memory's frames and the goal."""
        to_frames = self._from(z_obs)
        to_plan = self.model.log_scores(z_obs[None], plan.embeddings)[0].double().cpu().numpy()
        return to_plan - _logsumexp(np.append(to_frames, to_plan[-1]))

    @torch.no_grad()
    def alike(self, node: int, threshold: float) -> list[int]:
        """`node` and every frame linked to it both ways with log p >= threshold."""
        forward = self.zw[node] @ self.z.T
        out_log_p = forward.double().cpu().numpy() - self.normaliser[node]
        into_log_p = (self.zw @ self.z[node]).double().cpu().numpy() - self.normaliser
        linked = (out_log_p >= threshold) & (into_log_p >= threshold)
        linked[node] = True
        return [int(i) for i in np.nonzero(linked)[0]]

    def with_nodes(self, images: np.ndarray) -> tuple[MemoryPlanner, int]:
        raise HtmError("a memory graph holds every frame already; leave out --refine-nodes and --task-nodes")


def memory_planner(
    store: Store, models: Models, settings: PlanningSettings, device: torch.device
) -> tuple[MemoryPlanner, ArtifactInfo]:
    """The memory graph of the models' dataset (a cached `memory` artifact) and its planner."""
    if models.frames is None:
        raise HtmError("a memory graph is built over a dataset's frames; pass --frames DATASET")
    if settings.execute.refine_nodes or settings.execute.task_nodes:
        raise HtmError("a memory graph holds every frame already; leave out --refine-nodes and --task-nodes")
    if settings.graph.weight not in MEMORY_WEIGHTS:
        raise HtmError(f"a memory graph weighs edges by {', '.join(MEMORY_WEIGHTS)}; pass --weight density")
    built = build_memory(store, models.frames, models.connectivity, settings.graph, device)
    model = load_connectivity(models.connectivity, device)
    memory = Memory.read(built.info)
    dataset, size = models.frames, memory.context.shape[0]
    planner = MemoryPlanner(
        memory, lambda flat: read_frames(dataset, flat, size), model, settings.graph, settings.plan, device
    )
    return planner, built.info
