"""The energy model's losses: InfoNCE over positives and negatives, and the plausibility loss."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch.nn import functional as F

from stages.core.config import CpcConfig
from stages.core.precision import full_precision
from stages.data.datasets import Frames, float_images
from stages.nets.connectivity import Connectivity
from stages.training import distributed
from stages.training.anchors import BalancedAnchors
from stages.training.cpc_banks import Banks
from stages.training.stratum_horizon import StratumHorizon


def group_rows(groups: np.ndarray, per_group: int) -> np.ndarray:
    """The rows of the chosen groups in an array of consecutive groups of `per_group` rows each."""
    return (groups[:, None] * per_group + np.arange(per_group)[None]).ravel()


Alter = Callable[[np.ndarray, np.random.Generator], np.ndarray]
"""A domain's alteration of uint8 (N, h, w, 3) frames (`DomainSpec.altered`)."""


def altered(alter: Alter, images: torch.Tensor, rng: np.random.Generator) -> torch.Tensor:
    """uint8 (N, 3, h, w) frames as the domain alters them."""
    changed = alter(np.ascontiguousarray(images.permute(0, 2, 3, 1).numpy()), rng)
    return torch.from_numpy(np.ascontiguousarray(changed)).permute(0, 3, 1, 2)


def contrastive_logits(
    model: Connectivity,
    frames: Frames,
    bank: torch.Tensor | None,
    config: CpcConfig,
    rng: np.random.Generator,
    device: torch.device,
    c: np.ndarray,
    alter: Alter | None = None,
    anchors: BalancedAnchors | None = None,
    groups: slice = slice(None),
    horizon: StratumHorizon | None = None,
) -> torch.Tensor:
    """(G, P, P + M + A + H) logits for the G contexts c: each anchor against its positive, the other
    anchors' positives, extra frames of its context, the positives as `alter` changes them and
    hallucinations of its context. The positive of anchor p is column p. Anchors are drawn uniformly
    over frames, or by `anchors` when given. Everything is drawn for all G contexts; only the `groups`
    of them are embedded and scored (one process's share of a batch)."""
    G, P, M = len(c), config.anchors_per_context, config.negatives
    A = P * config.altered_negatives if alter is not None else 0
    H = config.hallucinated_negatives if bank is not None else 0
    cc = np.repeat(c, P)
    if anchors is None:
        _, j, t, k = frames.sample_index(rng, G * P, config.max_k, config.min_k, config.k_decay)
    else:
        j, t, k = anchors.sample(rng, cc, config.max_k, config.min_k, config.k_decay)
    if horizon is not None:
        k = horizon.limit(rng, (cc, j, t), k, (config.min_k, config.max_k), config.k_decay)
    _, jn, tn, _ = frames.sample_index(rng, G * M, 1)
    positives = frames.observations[cc, j, t + k]
    parts = [frames.observations[cc, j, t], positives, frames.observations[np.repeat(c, M), jn, tn]]
    if alter is not None and A:
        parts.append(altered(alter, positives.repeat_interleave(config.altered_negatives, dim=0), rng))
    if bank is not None and H:
        parts.append(bank[np.repeat(c, H), rng.integers(bank.shape[1], size=G * H)])
    counts = [P, P, M] + ([A] if A else []) + ([H] if H else [])
    if groups != slice(None):
        mine = np.arange(G)[groups]
        parts = [part[group_rows(mine, n)] for part, n in zip(parts, counts, strict=True)]
        c, G = c[mine], len(mine)
    images = float_images(torch.cat(parts), device)
    contexts = float_images(torch.cat([frames.contexts[np.repeat(c, n)] for n in counts]), device)
    z = model.embed(images, contexts).float()
    chunks = torch.split(z, [G * n for n in counts])
    anchor_z, *candidates = (chunk.view(G, -1, chunk.shape[-1]) for chunk in chunks)
    with full_precision(device):
        return torch.einsum("gpz,gqz->gpq", anchor_z @ model.W.T, torch.cat(candidates, dim=1))


def plausibility_loss(
    model: Connectivity,
    frames: Frames,
    banks: Banks,
    n: int,
    c: np.ndarray,
    rng: np.random.Generator,
    groups: slice = slice(None),
) -> torch.Tensor:
    """Binary cross-entropy of the plausibility head: reconstructions of real frames (label 1) against
    prior samples (label 0), n of each per context; drawn for all of c, scored for its `groups`."""
    cc = np.repeat(c, n)
    real_at = rng.integers(banks.reconstructions.shape[1], size=len(cc))
    fake_at = rng.integers(banks.samples.shape[1], size=len(cc))
    rows = group_rows(np.arange(len(c))[groups], n)
    cc = cc[rows]
    real = banks.reconstructions[cc, real_at[rows]]
    fake = banks.samples[cc, fake_at[rows]]
    device = model.W.device
    images = float_images(torch.cat([real, fake]), device)
    contexts = float_images(frames.contexts[np.tile(cc, 2)], device)
    logits = model.plausibility(model.embed(images, contexts)).float()
    labels = torch.cat([torch.ones(len(cc)), torch.zeros(len(cc))]).to(device)
    return F.binary_cross_entropy_with_logits(logits, labels)


def cpc_step(
    model: Connectivity,
    frames: Frames,
    negatives: torch.Tensor | None,
    plausibility_banks: Banks | None,
    config: CpcConfig,
    device: torch.device,
    alter: Alter | None = None,
    anchors: BalancedAnchors | None = None,
    horizon: StratumHorizon | None = None,
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    """InfoNCE with `negatives` (CVAE samples, or None) and frames as `alter` changes them, plus the
    plausibility loss when banks are given; anchors drawn by `anchors` when given, their positives kept
    within `horizon` when given."""

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        c = frames.choose_contexts(rng, config.contexts_per_batch)
        mine = distributed.share(len(c), "--contexts-per-batch")
        logits = contrastive_logits(
            model, frames, negatives, config, rng, device, c, alter, anchors, mine, horizon
        )
        G, P, _ = logits.shape
        labels = torch.arange(P, device=device).repeat(G)
        loss = F.cross_entropy(logits.reshape(G * P, -1), labels)
        if plausibility_banks is not None:
            n = config.plausibility_samples
            bce = plausibility_loss(model, frames, plausibility_banks, n, c, rng, mine)
            loss = loss + config.plausibility_weight * bce
        return loss

    return step
