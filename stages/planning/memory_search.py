"""Search over a sparse memory graph: its edges in CSR order, the start joined as one more row and the goal
through its incoming edges, today's widest-path pruning found by bisection over the edges' scores, and
Dijkstra. Memory is O(edges); nothing is ever N x N."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from stages.planning.memory_edges import MemoryEdges
from stages.planning.search import Path

MEMORY_WEIGHTS = ("density", "energy", "binary")


@dataclass(frozen=True)
class Joins:
    """How the start and the goal enter the graph: the start's edges out, the goal's edges in."""

    start_to: np.ndarray
    start_log_p: np.ndarray
    goal_from: np.ndarray
    goal_log_p: np.ndarray
    direct_log_p: float
    """log p(start -> goal)."""
    start_log_f: np.ndarray
    """The raw scores log f of the start's edges (the `energy` weight's), and below of the goal's."""
    goal_log_f: np.ndarray
    direct_log_f: float

    def without(self, goal_ok: np.ndarray) -> Joins:
        """The joins with only the goal's edges from the frames marked in ``goal_ok``."""
        return dataclasses.replace(
            self,
            goal_from=self.goal_from[goal_ok],
            goal_log_p=self.goal_log_p[goal_ok],
            goal_log_f=self.goal_log_f[goal_ok],
        )


@dataclass(frozen=True)
class SparseGraph:
    """The memory's edges in CSR order: row i holds frame i's steps and shortcuts."""

    indptr: np.ndarray
    indices: np.ndarray
    log_p: np.ndarray
    log_f: np.ndarray
    """The raw score log f = log p + the source frame's normaliser (the `energy` weight's)."""
    fixed: np.ndarray
    """True for the data's own steps: feasible because they happened, never pruned."""
    sorted_scores: np.ndarray
    """The non-fixed edges' log p, ascending (the pruning threshold's candidates)."""

    @property
    def size(self) -> int:
        return len(self.indptr) - 1

    @classmethod
    def of(cls, edges: MemoryEdges) -> SparseGraph:
        n, k = edges.shortcut_to.shape
        has_next = edges.following >= 0
        src = np.concatenate([np.nonzero(has_next)[0], np.repeat(np.arange(n), k)])
        dst = np.concatenate([edges.following[has_next], edges.shortcut_to.ravel()])
        log_p = np.concatenate([edges.following_log_p[has_next], edges.shortcut_log_p.ravel()])
        fixed = np.concatenate([np.ones(int(has_next.sum()), bool), np.zeros(n * k, bool)])
        keep = np.isfinite(log_p) | fixed
        src, dst, log_p, fixed = src[keep], dst[keep], log_p[keep], fixed[keep]
        # A shortcut that repeats a step is the step: stable sort puts the step (listed first) first.
        order = np.lexsort((~fixed, dst, src))
        pair = src[order] * n + dst[order]
        first = order[np.r_[True, pair[1:] != pair[:-1]]]
        src, dst, log_p, fixed = src[first], dst[first], log_p[first].astype(np.float64), fixed[first]
        indptr = np.zeros(n + 1, np.int64)
        np.cumsum(np.bincount(src, minlength=n), out=indptr[1:])
        log_f = log_p + edges.normaliser[src]
        return cls(indptr, dst.astype(np.int64), log_p, log_f, fixed, np.sort(log_p[~fixed]))

    def with_start(self, joins: Joins) -> tuple[csr_matrix, np.ndarray, np.ndarray, np.ndarray]:
        """The (n + 1) x (n + 1) pattern with the start as row n, and every entry's log p, log f and
        fixedness."""
        n = self.size
        order = np.argsort(joins.start_to)
        indptr = np.append(self.indptr, self.indptr[-1] + len(order))
        indices = np.concatenate([self.indices, joins.start_to[order]])
        log_p = np.concatenate([self.log_p, joins.start_log_p[order]])
        log_f = np.concatenate([self.log_f, joins.start_log_f[order]])
        fixed = np.concatenate([self.fixed, np.zeros(len(order), bool)])
        pattern = csr_matrix((np.ones(len(indices)), indices, indptr), shape=(n + 1, n + 1))
        return pattern, log_p, log_f, fixed


def _kept(pattern: csr_matrix, keep: np.ndarray, values: np.ndarray) -> csr_matrix:
    data = np.where(keep, values, 0.0)
    graph = csr_matrix((data, pattern.indices.copy(), pattern.indptr.copy()), shape=pattern.shape)
    graph.eliminate_zeros()  # in place: the pattern's own arrays must not be shared
    return graph


def _reaches_goal(pattern: csr_matrix, keep: np.ndarray, start: int, joins: Joins, threshold: float) -> bool:
    if joins.direct_log_p >= threshold:
        return True
    reached = breadth_first_order(
        _kept(pattern, keep, np.ones(len(keep))), start, directed=True, return_predecessors=False
    )
    into_goal = joins.goal_from[joins.goal_log_p >= threshold]
    return bool(np.isin(into_goal, reached).any())


def connecting_threshold(
    graph: SparseGraph,
    pattern: csr_matrix,
    log_p: np.ndarray,
    fixed: np.ndarray,
    usable: np.ndarray,
    joins: Joins,
) -> float:
    """The largest threshold t on log p at which the start still reaches the goal over the data's steps
    and the edges with log p >= t (the bottleneck of the widest path); the smallest score when nothing
    connects them."""
    start = graph.size
    extra = np.concatenate([joins.start_log_p, joins.goal_log_p, [joins.direct_log_p]])
    extra = np.sort(extra[np.isfinite(extra)])
    scores = np.insert(graph.sorted_scores, np.searchsorted(graph.sorted_scores, extra), extra)
    if not len(scores):
        return -np.inf
    lo, hi = 0, len(scores) - 1
    if not _reaches_goal(pattern, usable & (fixed | (log_p >= scores[lo])), start, joins, scores[lo]):
        return float(scores[0])
    while lo < hi:
        mid = (lo + hi + 1) // 2
        keep = usable & (fixed | (log_p >= scores[mid]))
        if _reaches_goal(pattern, keep, start, joins, scores[mid]):
            lo = mid
        else:
            hi = mid - 1
    return float(scores[lo])


def edge_costs(log_p: np.ndarray, log_f: np.ndarray, weight: str, power: float, top: float) -> np.ndarray:
    """Each edge's cost: `density` 1 / p, `energy` 1 / f relative to the largest f (``top`` its log),
    `binary` 1; raised to ``power``."""
    if weight == "binary":
        costs = np.ones_like(log_p)
    elif weight == "density":
        costs = np.exp(-np.minimum(log_p, 0.0))
    elif weight == "energy":
        costs = np.exp(-np.clip(log_f - top, -80.0, 0.0))
    else:
        raise ValueError(f"a memory graph weighs edges by {' or '.join(MEMORY_WEIGHTS)}, not {weight!r}")
    return costs if power == 1.0 else costs**power


def memory_path(
    graph: SparseGraph,
    joins: Joins,
    avoided: np.ndarray,
    weight: str = "density",
    prune: bool = True,
    slack: float = 0.5,
    power: float = 1.0,
) -> Path:
    """The cheapest path from the start (node n) to the goal (node n + 1) over the memory's frames (never
    through those marked in ``avoided``, bool (n,)), its edges pruned below slack x the widest path's
    bottleneck unless they are the data's own steps."""
    n = graph.size
    start, goal = n, n + 1
    pattern, log_p, log_f, fixed = graph.with_start(joins)
    blocked = np.append(avoided, False)
    rows = np.repeat(np.arange(n + 1), np.diff(pattern.indptr))
    usable = ~(blocked[rows] | blocked[pattern.indices])
    joins = joins.without(~avoided[joins.goal_from])
    threshold = -np.inf
    if prune:
        threshold = connecting_threshold(graph, pattern, log_p, fixed, usable, joins) + float(np.log(slack))
    keep = usable & np.isfinite(log_p) & (fixed | (log_p >= threshold))
    top = float(max(log_f.max(initial=-np.inf), joins.goal_log_f.max(initial=-np.inf), joins.direct_log_f))
    costs = edge_costs(log_p, log_f, weight, power, top)
    distances, predecessors = dijkstra(
        _kept(pattern, keep, costs), directed=True, indices=start, return_predecessors=True
    )
    into = np.isfinite(joins.goal_log_p) & (joins.goal_log_p >= threshold)
    via, via_log_p, via_log_f = joins.goal_from[into], joins.goal_log_p[into], joins.goal_log_f[into]
    totals = distances[via] + edge_costs(via_log_p, via_log_f, weight, power, top)
    direct = edge_costs(np.array([joins.direct_log_p]), np.array([joins.direct_log_f]), weight, power, top)[0]
    best = int(np.argmin(totals)) if len(totals) else -1
    if joins.direct_log_p >= threshold and (best < 0 or direct <= totals[best]):
        return Path([start, goal], float(direct), float(threshold))
    if best < 0 or not np.isfinite(totals[best]):
        return Path([start, goal], float("inf"), float(threshold))
    nodes = [goal, int(via[best])]
    while nodes[-1] != start:
        nodes.append(int(predecessors[nodes[-1]]))
    return Path(nodes[::-1], float(totals[best]), float(threshold))
