"""The edges of a memory graph over every frame of a dataset: the data's own steps, and for each frame a few
shortcuts to the frames the energy model links it to most strongly, computed in row chunks so that no N x N
matrix is ever held."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from stages.core.config import MEMORY_SHORTCUTS

SHORTCUTS = MEMORY_SHORTCUTS
"""How a frame's shortcuts are chosen: `both-ways` by min(log p(i -> j), log p(j -> i)), the frames it is
linked to in both directions (transitions that can be undone; a grasp, which cannot, comes only from the
data's own steps); `forward` by log p(i -> j) alone."""

ROW_CHUNK = 1024
"""Frames whose candidate rows are scored at once (a ROW_CHUNK x candidates float32 matrix)."""

Advance = Callable[[int], None]


@dataclass(frozen=True)
class MemoryEdges:
    """Edges of a memory graph of n frames; every log p is log f(i -> j) normalised over the candidates."""

    following: np.ndarray
    """int64 (n,): the next frame of the same trajectory, -1 at a trajectory's last frame."""
    following_log_p: np.ndarray
    """float32 (n,): log p of the step to the next frame (-inf where there is none)."""
    shortcut_to: np.ndarray
    """int64 (n, k): each frame's shortcut targets."""
    shortcut_log_p: np.ndarray
    """float32 (n, k): log p(i -> shortcut_to[i, m])."""
    normaliser: np.ndarray
    """float64 (n,): log sum over the candidates s (s != i) of f(i -> s)."""
    candidates: np.ndarray
    """int64 (c,): the frames every row's normaliser and shortcuts were computed over."""


def following_frames(grid: tuple[int, ...]) -> np.ndarray:
    """The next frame's flat index in a (contexts, trajectories, steps) grid of frames, -1 after the last
    step of each trajectory."""
    steps = grid[-1]
    flat = np.arange(int(np.prod(grid)), dtype=np.int64)
    return np.where(flat % steps == steps - 1, -1, flat + 1)


def candidate_frames(n: int, limit: int, seed: int) -> np.ndarray:
    """Every frame when there are at most ``limit`` (0: no limit), else ``limit`` of them drawn at random."""
    if not limit or n <= limit:
        return np.arange(n, dtype=np.int64)
    return np.sort(np.random.default_rng(seed).choice(n, size=limit, replace=False)).astype(np.int64)


def _exclude_self(scores: torch.Tensor, rows: slice, candidates: torch.Tensor) -> torch.Tensor:
    """The (rows, candidates) scores with -inf where the candidate is the row's own frame."""
    index = torch.arange(rows.start, rows.stop, device=candidates.device)
    column = torch.searchsorted(candidates, index).clamp(max=len(candidates) - 1)
    own = candidates[column] == index
    scores[torch.nonzero(own).flatten(), column[own]] = -torch.inf
    return scores


@torch.no_grad()
def normalisers(
    zw: torch.Tensor, to: torch.Tensor, candidates: torch.Tensor, advance: Advance | None = None
) -> torch.Tensor:
    """float64 (n,): log sum over the candidates s (s != i) of f(i -> s) = exp(z_s^T W z_i), from the
    rows zw = z W^T and the candidates' embeddings ``to``."""
    parts = []
    for begin in range(0, len(zw), ROW_CHUNK):
        rows = slice(begin, min(begin + ROW_CHUNK, len(zw)))
        scores = _exclude_self(zw[rows] @ to.T, rows, candidates)
        parts.append(torch.logsumexp(scores, dim=1).double())
        if advance:
            advance(rows.stop - rows.start)
    return torch.cat(parts)


@torch.no_grad()
def memory_edges(
    z: torch.Tensor,
    W: torch.Tensor,
    following: np.ndarray,
    k: int,
    shortcuts: str = "both-ways",
    candidate_limit: int = 0,
    seed: int = 0,
    advance: Advance | None = None,
) -> MemoryEdges:
    """The memory graph's edges for frame embeddings z (n, d) of a model with log f(i -> j) = z_j^T W z_i;
    ``advance`` is called with the frames done, twice per frame (normalisers, then shortcuts)."""
    if shortcuts not in SHORTCUTS:
        raise ValueError(f"unknown shortcuts {shortcuts!r}; choose one of {', '.join(SHORTCUTS)}")
    n = len(z)
    candidates_np = candidate_frames(n, candidate_limit, seed)
    candidates = torch.from_numpy(candidates_np).to(z.device)
    zw, to = z @ W.T, z[candidates]
    norm = normalisers(zw, to, candidates, advance)
    k = min(k, len(candidates) - 1)
    to_w, to_norm = zw[candidates], norm[candidates].float()
    targets, values = [], []
    for begin in range(0, n, ROW_CHUNK):
        rows = slice(begin, min(begin + ROW_CHUNK, n))
        forward = _exclude_self(zw[rows] @ to.T - norm[rows, None].float(), rows, candidates)
        rank = forward if shortcuts == "forward" else torch.minimum(forward, z[rows] @ to_w.T - to_norm)
        best = torch.topk(rank, k, dim=1).indices
        targets.append(candidates[best])
        values.append(torch.gather(forward, 1, best))
        if advance:
            advance(rows.stop - rows.start)
    nxt = torch.from_numpy(np.maximum(following, 0)).to(z.device)
    step_log_p = (zw * z[nxt]).sum(1).double() - norm
    step_log_p = torch.where(torch.from_numpy(following >= 0).to(z.device), step_log_p, -torch.inf)
    return MemoryEdges(
        following=following.astype(np.int64),
        following_log_p=step_log_p.float().cpu().numpy(),
        shortcut_to=torch.cat(targets).cpu().numpy().astype(np.int64),
        shortcut_log_p=torch.cat(values).cpu().numpy().astype(np.float32),
        normaliser=norm.cpu().numpy(),
        candidates=candidates_np,
    )
