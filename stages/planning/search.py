"""Graph search over hallucinated observations: edge weights, automatic pruning, Dijkstra."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.special import logsumexp

WEIGHTS = ("density", "energy", "binary")


def normalised_log_scores(log_scores: np.ndarray) -> np.ndarray:
    """log p(i -> j) = log f(i -> j) - log sum_s f(i -> s), self-transitions excluded from the sum."""
    masked = log_scores.astype(np.float64, copy=True)
    np.fill_diagonal(masked, -np.inf)
    return masked - logsumexp(masked, axis=1, keepdims=True)


def edge_weights(log_scores: np.ndarray, weight: str, log_p: np.ndarray | None = None) -> np.ndarray:
    """Weight of edge i -> j: the density ratio sum_s f(i, s) / f(i, j), the energy 1 / f(i, j), or
    `binary` (SPTM's): 1 for every edge, so that which edges exist is decided by the pruning threshold
    alone and the search finds the path of fewest edges above it. `log_p`: the scores' normalised log p
    when already computed."""
    if weight == "density":
        with np.errstate(over="ignore"):  # an edge too weak for a float64 weight is no edge
            return np.exp(-(normalised_log_scores(log_scores) if log_p is None else log_p))
    if weight == "energy":
        shifted = log_scores - log_scores.max()
        weights = np.exp(-np.clip(shifted, -80, 0))
        np.fill_diagonal(weights, np.inf)
        return weights
    if weight == "binary":
        weights = np.ones(log_scores.shape, np.float64)
        np.fill_diagonal(weights, np.inf)
        return weights
    raise ValueError(f"unknown edge weight {weight!r}; choose one of {', '.join(WEIGHTS)}")


def connecting_threshold(log_p: np.ndarray, start: int, goal: int) -> float:
    """The largest threshold on log p(i -> j) whose surviving edges still lead from start to goal: the
    bottleneck of the widest path, found by Dijkstra with (max, min) in place of (min, +).

    Self-transitions and non-finite scores are no edges; when start is the goal, the largest edge is
    returned, and when no path exists, the smallest.
    """
    n = len(log_p)
    edges = np.where(np.isfinite(log_p), log_p, -np.inf)
    np.fill_diagonal(edges, -np.inf)
    if start == goal:
        return float(edges[np.isfinite(edges)].max())
    # A closed node's width is -inf and the update skips it, so the widest open node is a plain argmax.
    width = np.full(n, -np.inf)
    width[start] = np.inf
    open_nodes = np.ones(n, dtype=bool)
    through = np.empty(n)
    while True:
        u = int(width.argmax())
        widest = width[u]
        if widest == -np.inf:
            return float(edges[np.isfinite(edges)].min())
        if u == goal:
            return float(widest)
        open_nodes[u] = False
        width[u] = -np.inf
        np.minimum(edges[u], widest, out=through)
        np.maximum(width, through, out=width, where=open_nodes)


@dataclass(frozen=True)
class Path:
    nodes: list[int]
    cost: float
    threshold: float
    """Edges with log p below this were pruned (-inf when nothing was pruned)."""


def shortest_path(
    log_scores: np.ndarray,
    start: int,
    goal: int,
    weight: str = "density",
    prune: bool = True,
    slack: float = 0.5,
    power: float = 1.0,
) -> Path:
    """Dijkstra from start to goal over edge weights raised to `power`; `prune` keeps only edges with
    p >= slack x the tightest connecting p."""
    log_p = normalised_log_scores(log_scores)
    threshold = -np.inf
    if prune:
        threshold = connecting_threshold(log_p, start, goal) + np.log(slack)
    keep = log_p >= threshold
    np.fill_diagonal(keep, False)
    rows, columns = np.nonzero(keep)
    if weight == "density":
        with np.errstate(over="ignore"):
            weights = np.exp(-log_p[rows, columns])  # only the kept edges' weights
    else:
        weights = edge_weights(log_scores, weight, log_p)[rows, columns]
    if power != 1.0:
        weights = weights**power
    finite = np.isfinite(weights)
    if not finite.all():
        rows, columns, weights = rows[finite], columns[finite], weights[finite]
    graph = csr_matrix((weights, columns, row_pointers(rows, len(log_p))), shape=log_p.shape)
    distances, predecessors = dijkstra(graph, directed=True, indices=start, return_predecessors=True)
    if not np.isfinite(distances[goal]):
        return Path([start, goal], float("inf"), float(threshold))
    nodes = [goal]
    while nodes[-1] != start:
        nodes.append(int(predecessors[nodes[-1]]))
    return Path(nodes[::-1], float(distances[goal]), float(threshold))


def row_pointers(rows: np.ndarray, n: int) -> np.ndarray:
    """A CSR matrix's row pointers for edges listed row by row (as `np.nonzero` lists them)."""
    pointers = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=pointers[1:])
    return pointers
