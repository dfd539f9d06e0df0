import numpy as np
import pytest
import torch
from scipy.special import logsumexp

from stages.planning.memory_edges import candidate_frames, following_frames, memory_edges


def embeddings(n: int, d: int = 8, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    generator = torch.Generator().manual_seed(seed)
    z = torch.randn(n, d, generator=generator)
    return z, torch.eye(d) + 0.2 * torch.randn(d, d, generator=generator)


def dense_log_p(z: torch.Tensor, W: torch.Tensor) -> np.ndarray:
    scores = ((z @ W.T) @ z.T).double().numpy()
    np.fill_diagonal(scores, -np.inf)
    return scores - logsumexp(scores, axis=1, keepdims=True)


def test_following_frames_step_within_each_trajectory() -> None:
    assert following_frames((1, 2, 3)).tolist() == [1, 2, -1, 4, 5, -1]


def test_candidates_are_every_frame_up_to_the_limit() -> None:
    assert candidate_frames(5, 0, 0).tolist() == [0, 1, 2, 3, 4]
    drawn = candidate_frames(100, 10, 0)
    assert len(drawn) == 10 and len(set(drawn.tolist())) == 10 and np.all(np.diff(drawn) > 0)


@pytest.mark.parametrize("shortcuts", ["forward", "both-ways"])
def test_edges_match_the_dense_matrix(shortcuts: str) -> None:
    z, W = embeddings(300)
    following = following_frames((1, 10, 30))
    edges = memory_edges(z, W, following, 5, shortcuts)
    log_p = dense_log_p(z, W)
    full = ((z @ W.T) @ z.T).double().numpy()
    np.fill_diagonal(full, -np.inf)
    assert np.allclose(edges.normaliser, logsumexp(full, axis=1), atol=1e-4)
    rank = log_p if shortcuts == "forward" else np.minimum(log_p, log_p.T)
    expected = np.sort(np.argsort(-rank, axis=1)[:, :5], axis=1)
    assert np.array_equal(np.sort(edges.shortcut_to, axis=1), expected)
    rows = np.arange(300)[:, None]
    assert np.allclose(edges.shortcut_log_p, log_p[rows, edges.shortcut_to], atol=1e-4)
    steps = following >= 0
    assert np.allclose(edges.following_log_p[steps], log_p[np.nonzero(steps)[0], following[steps]], atol=1e-4)
    assert np.all(np.isneginf(edges.following_log_p[~steps]))
    assert not np.any(edges.shortcut_to == rows)


def test_edges_over_candidates_are_normalised_over_them_alone() -> None:
    z, W = embeddings(200, seed=1)
    edges = memory_edges(z, W, following_frames((1, 4, 50)), 3, candidate_limit=50, seed=2)
    chosen = edges.candidates
    assert len(chosen) == 50 and np.isin(edges.shortcut_to, chosen).all()
    full = ((z @ W.T) @ z[torch.from_numpy(chosen)].T).double().numpy()
    full[
        np.isin(np.arange(200), chosen).nonzero()[0],
        np.searchsorted(chosen, np.arange(200)[np.isin(np.arange(200), chosen)]),
    ] = -np.inf
    assert np.allclose(edges.normaliser, logsumexp(full, axis=1), atol=1e-4)


def test_unknown_shortcut_rule_is_refused() -> None:
    z, W = embeddings(10)
    with pytest.raises(ValueError, match="both-ways"):
        memory_edges(z, W, following_frames((1, 1, 10)), 2, "sideways")
