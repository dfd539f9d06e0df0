import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from stages.planning.search import (
    WEIGHTS,
    connecting_threshold,
    edge_weights,
    normalised_log_scores,
    shortest_path,
)


def chain_scores(n: int, near: float = 5.0, far: float = -5.0) -> np.ndarray:
    scores = np.full((n, n), far)
    for i in range(n - 1):
        scores[i, i + 1] = scores[i + 1, i] = near
    return scores


def test_normalised_scores_are_log_probabilities_over_other_nodes() -> None:
    log_p = normalised_log_scores(np.random.default_rng(0).normal(size=(6, 6)))
    assert np.allclose(np.exp(log_p).sum(1), 1.0)
    assert np.all(np.isneginf(np.diag(log_p)))


def test_density_weights_are_inverse_normalised_scores() -> None:
    scores = np.random.default_rng(1).normal(size=(5, 5))
    weights = edge_weights(scores, "density")
    off = ~np.eye(5, dtype=bool)
    assert np.all(weights[off] >= 1.0)
    assert np.allclose(1.0 / weights[off], np.exp(normalised_log_scores(scores))[off])


def test_path_follows_feasible_steps_instead_of_a_weak_shortcut() -> None:
    scores = chain_scores(8)
    scores[0, 7] = 0.0
    assert shortest_path(scores, 0, 7).nodes == list(range(8))
    assert shortest_path(scores, 0, 7, prune=False).nodes == list(range(8))
    assert shortest_path(scores, 0, 7, weight="energy", prune=False).nodes == list(range(8))


def test_a_strong_direct_edge_is_taken() -> None:
    scores = chain_scores(8)
    scores[0, 7] = 6.0
    assert shortest_path(scores, 0, 7).nodes == [0, 7]


def test_connecting_threshold_is_the_tightest_that_keeps_start_and_goal_joined() -> None:
    rng = np.random.default_rng(3)
    scores = rng.normal(size=(30, 30)) * 3
    log_p = normalised_log_scores(scores)
    threshold = connecting_threshold(log_p, 0, 29)
    tight = shortest_path(scores, 0, 29, slack=1.0)
    assert np.isfinite(tight.cost) and tight.nodes[0] == 0 and tight.nodes[-1] == 29
    assert all(log_p[a, b] >= threshold for a, b in zip(tight.nodes, tight.nodes[1:], strict=False))
    above = np.nextafter(threshold, np.inf)
    kept = log_p >= above
    reachable = {0}
    frontier = [0]
    while frontier:
        node = frontier.pop()
        for nxt in np.nonzero(kept[node])[0]:
            if nxt not in reachable:
                reachable.add(int(nxt))
                frontier.append(int(nxt))
    assert 29 not in reachable


def test_pruning_with_slack_keeps_more_edges() -> None:
    scores = np.random.default_rng(4).normal(size=(20, 20)) * 3
    tight = shortest_path(scores, 0, 19, slack=1.0)
    loose = shortest_path(scores, 0, 19, slack=0.1)
    assert loose.threshold == pytest.approx(tight.threshold + np.log(0.1))
    assert loose.cost <= tight.cost


def test_unknown_weight_is_rejected() -> None:
    with pytest.raises(ValueError, match="unknown edge weight"):
        edge_weights(np.zeros((2, 2)), "cosine")


def bisected_threshold(log_p: np.ndarray, start: int, goal: int) -> float:
    """The threshold as the earlier planner found it: a binary search over the edge values, with a
    breadth-first search at every step."""
    off_diagonal = log_p[~np.eye(len(log_p), dtype=bool)]
    candidates = np.unique(off_diagonal[np.isfinite(off_diagonal)])

    def reaches(threshold: float) -> bool:
        graph = csr_matrix(log_p >= threshold)
        return bool(np.isin(goal, breadth_first_order(graph, start, return_predecessors=False)))

    low, high = 0, len(candidates) - 1
    while low < high:
        mid = (low + high + 1) // 2
        low, high = (mid, high) if reaches(candidates[mid]) else (low, mid - 1)
    return float(candidates[low])


@pytest.mark.parametrize("seed", range(40))
def test_widest_path_threshold_agrees_with_the_bisection(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 60))
    scores = rng.normal(size=(n, n)) * rng.uniform(0.5, 10)
    if seed % 3 == 0:
        scores = scores.round(0)  # many equal edges
    log_p = normalised_log_scores(scores)
    start, goal = (int(i) for i in rng.integers(n, size=2))
    if seed % 2:
        edge = log_p[start, (start + 1) % n]
        log_p[rng.random((n, n)) < 0.7] = -np.inf  # sparse: often no path at all
        log_p[start, (start + 1) % n] = edge
    assert connecting_threshold(log_p, start, goal) == bisected_threshold(log_p, start, goal)


def test_binary_weights_take_the_fewest_edges_above_the_pruning_threshold() -> None:
    scores = chain_scores(6)
    scores[0, 3] = scores[3, 5] = 4.5  # weaker than the chain's links but strong enough to survive pruning
    assert shortest_path(scores, 0, 5, weight="binary").nodes == [0, 3, 5]
    scores[3, 5] = 3.0  # now pruned: the fewest edges left go through 4
    assert shortest_path(scores, 0, 5, weight="binary").nodes == [0, 3, 4, 5]
    assert shortest_path(scores, 0, 5, weight="binary", prune=False).nodes == [0, 5]
    weights = edge_weights(scores, "binary")
    assert np.all(np.diag(weights) == np.inf) and np.all(weights[~np.eye(6, dtype=bool)] == 1.0)


def test_a_higher_edge_power_passes_a_waypoint_between_the_ends_of_a_long_edge() -> None:
    scores = chain_scores(3)
    scores[1, 0] = -5.0  # from the middle node, only forward
    scores[0, 2] = 4.8  # weaker than the first step, cheaper than both steps at power 1
    assert shortest_path(scores, 0, 2, prune=False).nodes == [0, 2]
    through = shortest_path(scores, 0, 2, prune=False, power=3.0)
    assert through.nodes == [0, 1, 2]
    assert through.cost == pytest.approx((edge_weights(scores, "density") ** 3)[[0, 1], [1, 2]].sum())


def dense_shortest_path(
    log_scores: np.ndarray, start: int, goal: int, weight: str, prune: bool, power: float
) -> tuple[list[int], float]:
    """The path as the earlier search found it: every edge's weight, a dense mask and a COO-built graph."""
    log_p = normalised_log_scores(log_scores)
    weights = edge_weights(log_scores, weight, log_p) ** power
    threshold = connecting_threshold(log_p, start, goal) + np.log(0.5) if prune else -np.inf
    keep = (log_p >= threshold) & np.isfinite(weights)
    np.fill_diagonal(keep, False)
    graph = csr_matrix((weights[keep], np.nonzero(keep)), shape=weights.shape)
    distances, predecessors = dijkstra(graph, directed=True, indices=start, return_predecessors=True)
    if not np.isfinite(distances[goal]):
        return [start, goal], float("inf")
    nodes = [goal]
    while nodes[-1] != start:
        nodes.append(int(predecessors[nodes[-1]]))
    return nodes[::-1], float(distances[goal])


@pytest.mark.parametrize("seed", range(30))
def test_the_search_over_kept_edges_finds_the_dense_searchs_path(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 80))
    scores = rng.normal(size=(n, n)) * rng.uniform(0.5, 10)
    if seed % 2:
        scores[rng.random((n, n)) < 0.5] = -np.inf  # missing edges
    if seed % 5 == 0:
        scores[0, 1] = -800.0  # a density weight that overflows to inf
    start, goal = (int(i) for i in rng.integers(n, size=2))
    weight, prune, power = WEIGHTS[seed % 3], bool(seed % 4), (1.0, 2.0)[seed % 2]
    path = shortest_path(scores, start, goal, weight, prune, 0.5, power)
    assert (path.nodes, path.cost) == dense_shortest_path(scores, start, goal, weight, prune, power)
