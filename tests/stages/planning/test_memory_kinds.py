import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from stages.core.config import GraphConfig
from stages.planning.build_memory import memory_spec
from stages.planning.memory_edges import following_frames, memory_edges
from stages.planning.memory_kinds import memory_kinds, within_kind
from stages.planning.memory_search import Joins, SparseGraph, memory_path


def edges_of_two_kinds():
    """A memory of two trajectories of 5 frames whose kind changes at frame 2 of each; every frame's 4
    shortcuts chosen among all frames."""
    torch.manual_seed(0)
    z = torch.randn(10, 4)
    edges = memory_edges(z, torch.eye(4), following_frames((1, 2, 5)), 4)
    kinds = np.array([0, 0, 1, 1, 1, 0, 0, 1, 1, 1])
    return edges, kinds


def test_shortcuts_across_kinds_are_dropped_and_the_rest_kept() -> None:
    edges, kinds = edges_of_two_kinds()
    kept = within_kind(edges, kinds)
    across = kinds[edges.shortcut_to] != kinds[:, None]
    assert across.any() and (~across).any()
    assert np.all(np.isneginf(kept.shortcut_log_p[across]))
    assert np.array_equal(kept.shortcut_log_p[~across], edges.shortcut_log_p[~across])
    assert np.array_equal(kept.following, edges.following)
    assert np.array_equal(kept.following_log_p, edges.following_log_p)


def test_a_search_changes_kind_only_on_the_datas_own_steps() -> None:
    edges, kinds = edges_of_two_kinds()
    graph = SparseGraph.of(within_kind(edges, kinds))
    joins = Joins(
        np.array([0]),
        np.array([0.0]),
        np.array([9]),
        np.array([0.0]),
        -np.inf,
        np.zeros(1),
        np.zeros(1),
        -np.inf,
    )
    path = memory_path(graph, joins, np.zeros(10, bool), prune=False)
    inner = path.nodes[1:-1]
    for a, b in zip(inner, inner[1:], strict=False):
        assert kinds[a] == kinds[b] or edges.following[a] == b, (
            f"{a} -> {b} changes kind off the data's steps"
        )


def test_a_domain_without_kinds_of_frame_refuses(tiny_pipeline) -> None:
    with pytest.raises(HtmError, match="--memory-within-kind"):
        memory_kinds(tiny_pipeline.dataset)


def test_the_option_enters_the_memorys_key_only_when_on(tiny_pipeline) -> None:
    plain = memory_spec(tiny_pipeline.dataset, tiny_pipeline.connectivity, GraphConfig())
    on = memory_spec(tiny_pipeline.dataset, tiny_pipeline.connectivity, GraphConfig(memory_within_kind=True))
    assert "within_kind" not in plain.params and on.params["within_kind"] is True
