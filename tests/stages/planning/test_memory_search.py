import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from stages.planning.memory_edges import MemoryEdges
from stages.planning.memory_search import Joins, SparseGraph, connecting_threshold, memory_path
from stages.planning.search import connecting_threshold as dense_threshold


def edges_of(
    following: list[int], following_log_p: list[float], to: list[list[int]], log_p: list[list[float]]
) -> MemoryEdges:
    n = len(following)
    return MemoryEdges(
        following=np.array(following, np.int64),
        following_log_p=np.array(following_log_p, np.float32),
        shortcut_to=np.array(to, np.int64),
        shortcut_log_p=np.array(log_p, np.float32),
        normaliser=np.zeros(n),
        candidates=np.arange(n),
    )


def joins(
    start_to: list[int],
    start_log_p: list[float],
    goal_from: list[int],
    goal_log_p: list[float],
    direct: float = -np.inf,
) -> Joins:
    """The ends' joins; the frames' normalisers are 0 here, so their raw scores are their log p."""
    return Joins(
        np.array(start_to),
        np.array(start_log_p, float),
        np.array(goal_from),
        np.array(goal_log_p, float),
        direct,
        np.array(start_log_p, float),
        np.array(goal_log_p, float),
        direct,
    )


def chain_memory(n: int = 6, step_log_p: float = -8.0) -> MemoryEdges:
    """One trajectory 0 -> 1 -> ... -> n - 1 whose steps the model scores weakly, and a strong shortcut
    from each frame to itself's neighbour two back (useless for going forward)."""
    following = list(range(1, n)) + [-1]
    return edges_of(
        following, [step_log_p] * (n - 1) + [-np.inf], [[max(i - 2, 0)] for i in range(n)], [[-0.5]] * n
    )


def test_the_datas_own_steps_are_never_pruned() -> None:
    graph = SparseGraph.of(chain_memory())
    path = memory_path(graph, joins([0], [-1.0], [5], [-1.0]), np.zeros(6, bool))
    assert path.nodes == [6, 0, 1, 2, 3, 4, 5, 7]
    assert path.threshold > -8.0  # the weak steps lie below it and are kept all the same


def test_a_strong_shortcut_beats_many_steps() -> None:
    memory = chain_memory()
    memory.shortcut_to[0, 0], memory.shortcut_log_p[0, 0] = 5, -0.1
    path = memory_path(SparseGraph.of(memory), joins([0], [-1.0], [5], [-1.0]), np.zeros(6, bool))
    assert path.nodes == [6, 0, 5, 7]


def test_avoided_frames_are_never_passed() -> None:
    memory = chain_memory()
    memory.shortcut_to[1, 0], memory.shortcut_log_p[1, 0] = 4, -3.0
    avoided = np.zeros(6, bool)
    avoided[2] = True
    path = memory_path(SparseGraph.of(memory), joins([0], [-1.0], [5], [-1.0]), avoided)
    assert path.nodes == [6, 0, 1, 4, 5, 7]


def test_no_connection_gives_the_direct_edge_at_infinite_cost() -> None:
    memory = chain_memory()
    memory.following[2] = -1
    path = memory_path(SparseGraph.of(memory), joins([0], [-1.0], [5], [-1.0]), np.zeros(6, bool))
    assert path.nodes == [6, 7] and path.cost == float("inf")


def test_threshold_and_path_match_the_dense_search_without_steps() -> None:
    rng = np.random.default_rng(3)
    n, k = 40, 6
    to = np.stack([rng.choice(np.delete(np.arange(n), i), k, replace=False) for i in range(n)])
    log_p = -rng.random((n, k)) * 6 - 1
    memory = edges_of([-1] * n, [-np.inf] * n, to.tolist(), log_p.tolist())
    ends = joins(
        list(range(5)), list(-rng.random(5) * 4 - 1), list(range(30, 40)), list(-rng.random(10) * 4 - 1)
    )
    dense = np.full((n + 2, n + 2), -np.inf)
    dense[np.repeat(np.arange(n), k), to.ravel()] = log_p.ravel()
    dense[n, ends.start_to] = ends.start_log_p
    dense[ends.goal_from, n + 1] = ends.goal_log_p
    graph = SparseGraph.of(memory)
    pattern, all_log_p, _, fixed = graph.with_start(ends)
    usable = np.ones(len(all_log_p), bool)
    assert connecting_threshold(graph, pattern, all_log_p, fixed, usable, ends) == pytest.approx(
        dense_threshold(dense, n, n + 1)
    )
    path = memory_path(graph, ends, np.zeros(n, bool), prune=False)
    weights = np.where(np.isfinite(dense), np.exp(-dense), 0.0)
    distances = dijkstra(csr_matrix(weights), directed=True, indices=n)
    assert path.cost == pytest.approx(distances[n + 1])
    assert path.nodes[0] == n and path.nodes[-1] == n + 1
    energy = memory_path(graph, ends, np.zeros(n, bool), weight="energy", prune=False)
    relative = np.where(
        np.isfinite(dense), np.exp(-np.clip(dense - dense[np.isfinite(dense)].max(), -80, 0)), 0.0
    )
    assert energy.cost == pytest.approx(dijkstra(csr_matrix(relative), directed=True, indices=n)[n + 1])
