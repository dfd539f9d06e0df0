"""`htm train-cpc`: the contrastive energy model f(o, o') = exp(z'^T W z) that scores feasible transitions."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import h5py
import numpy as np
import torch
from torch.nn import functional as F

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages import progress
from stages.anchors import BalancedAnchors, Strata, balanced_anchors
from stages.config import NO_BUDGET, CpcConfig, MemoryConfig
from stages.data import Frames, float_images, load_frames
from stages.domains import domain_spec
from stages.models import load_cvae
from stages.nets import CVAE, Connectivity
from stages.precision import autocast, full_precision, prepare, resolved
from stages.runner import StageOutcome, Work, Writer, run_stage
from stages.specs import cpc_spec
from stages.training import model_writer, train_stage
from stages.window import plan_window

HELD_OUT_PER_CONTEXT = 16

Alter = Callable[[np.ndarray, np.random.Generator], np.ndarray]
"""A domain's alteration of uint8 (N, h, w, 3) frames (`DomainSpec.altered`)."""


@dataclass(frozen=True)
class Banks:
    """Images drawn once per training context (uint8 (C, n, 3, h, w)): CVAE prior samples, CVAE
    reconstructions of real frames for training the plausibility head, and held-out reconstructions
    for setting its floor."""

    samples: torch.Tensor
    reconstructions: torch.Tensor
    held_out: torch.Tensor


@torch.no_grad()
def hallucination_bank(
    cvae: CVAE, frames: Frames, per_context: int, seed: int, device: torch.device
) -> torch.Tensor:
    """uint8 (C, per_context, 3, h, w): CVAE samples for every training context, drawn once."""
    generator = torch.Generator(device=device).manual_seed(seed)
    bank = []
    with progress.bar("hallucinate negatives", frames.n_contexts) as advance:
        for context in frames.contexts:
            images = cvae.sample(float_images(context[None], device), per_context, generator)
            bank.append(as_uint8(images))
            advance()
    return torch.stack(bank)


@torch.no_grad()
def reconstruction_bank(
    cvae: CVAE, frames: Frames, per_context: int, rng: np.random.Generator, device: torch.device
) -> torch.Tensor:
    """uint8 (C, per_context, 3, h, w): CVAE reconstructions of random real frames of every context."""
    bank = []
    for c in frames.each_context():
        j = rng.integers(frames.n_trajectories, size=per_context)
        t = rng.integers(frames.length + 1, size=per_context)
        images = float_images(frames.observations[c, j, t], device)
        contexts = float_images(frames.contexts[c].expand(per_context, -1, -1, -1), device)
        bank.append(as_uint8(cvae.reconstruct(images, contexts)))
    return torch.stack(bank)


def as_uint8(images: torch.Tensor) -> torch.Tensor:
    return (images.clamp(0, 1) * 255).round().to(torch.uint8).cpu()


def make_banks(cvae: CVAE, frames: Frames, config: CpcConfig, seed: int, device: torch.device) -> Banks:
    rng = np.random.default_rng(seed)
    return Banks(
        samples=hallucination_bank(cvae, frames, config.samples_per_context, seed, device),
        reconstructions=reconstruction_bank(cvae, frames, config.samples_per_context, rng, device),
        held_out=reconstruction_bank(cvae, frames, HELD_OUT_PER_CONTEXT, rng, device),
    )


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
) -> torch.Tensor:
    """(G, P, P + M + A + H) logits for the G contexts c: each anchor against its positive, the other
    anchors' positives, extra frames of its context, the positives as `alter` changes them and
    hallucinations of its context. The positive of anchor p is column p. Anchors are drawn uniformly
    over frames, or by `anchors` when given."""
    G, P, M = len(c), config.anchors_per_context, config.negatives
    A = P * config.altered_negatives if alter is not None else 0
    H = config.hallucinated_negatives if bank is not None else 0
    cc = np.repeat(c, P)
    if anchors is None:
        _, j, t, k = frames.sample_index(rng, G * P, config.max_k, config.min_k)
    else:
        j, t, k = anchors.sample(rng, cc, config.max_k, config.min_k)
    _, jn, tn, _ = frames.sample_index(rng, G * M, 1)
    positives = frames.observations[cc, j, t + k]
    parts = [frames.observations[cc, j, t], positives, frames.observations[np.repeat(c, M), jn, tn]]
    if alter is not None and A:
        parts.append(altered(alter, positives.repeat_interleave(config.altered_negatives, dim=0), rng))
    if bank is not None and H:
        parts.append(bank[np.repeat(c, H), rng.integers(bank.shape[1], size=G * H)])
    images = float_images(torch.cat(parts), device)
    counts = [P, P, M] + ([A] if A else []) + ([H] if H else [])
    contexts = float_images(torch.cat([frames.contexts[np.repeat(c, n)] for n in counts]), device)
    z = model.embed(images, contexts).float()
    chunks = torch.split(z, [G * n for n in counts])
    anchor_z, *candidates = (chunk.view(G, -1, chunk.shape[-1]) for chunk in chunks)
    with full_precision(device):
        return torch.einsum("gpz,gqz->gpq", anchor_z @ model.W.T, torch.cat(candidates, dim=1))


def plausibility_loss(
    model: Connectivity, frames: Frames, banks: Banks, n: int, c: np.ndarray, rng: np.random.Generator
) -> torch.Tensor:
    """Binary cross-entropy of the plausibility head: reconstructions of real frames (label 1) against
    prior samples (label 0), n of each per context."""
    cc = np.repeat(c, n)
    real = banks.reconstructions[cc, rng.integers(banks.reconstructions.shape[1], size=len(cc))]
    fake = banks.samples[cc, rng.integers(banks.samples.shape[1], size=len(cc))]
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
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    """InfoNCE with `negatives` (CVAE samples, or None) and frames as `alter` changes them, plus the
    plausibility loss when banks are given; anchors drawn by `anchors` when given."""

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        c = frames.choose_contexts(rng, config.contexts_per_batch)
        logits = contrastive_logits(model, frames, negatives, config, rng, device, c, alter, anchors)
        G, P, _ = logits.shape
        labels = torch.arange(P, device=device).repeat(G)
        loss = F.cross_entropy(logits.reshape(G * P, -1), labels)
        if plausibility_banks is not None:
            bce = plausibility_loss(model, frames, plausibility_banks, config.plausibility_samples, c, rng)
            loss = loss + config.plausibility_weight * bce
        return loss

    return step


@torch.no_grad()
def held_out_accuracy(
    model: Connectivity,
    frames: Frames,
    bank: torch.Tensor | None,
    config: CpcConfig,
    device: torch.device,
    alter: Alter | None = None,
) -> float:
    """How often the positive outscores every negative, over a fixed set of batches."""
    rng = np.random.default_rng(54321)
    hits = total = 0
    for _ in range(8):
        c = frames.choose_contexts(rng, config.contexts_per_batch)
        logits = contrastive_logits(model, frames, bank, config, rng, device, c, alter)
        hits += int((logits.argmax(-1) == torch.arange(logits.shape[1], device=device)).sum())
        total += logits.shape[0] * logits.shape[1]
    return hits / total


@torch.no_grad()
def bank_plausibility(model: Connectivity, frames: Frames, bank: torch.Tensor) -> torch.Tensor:
    """Plausibility log-odds of every image of a bank, each with its own context."""
    device = model.W.device
    n = bank.shape[1]
    scores = []
    for c in range(frames.n_contexts):
        contexts = float_images(frames.contexts[c].expand(n, -1, -1, -1), device)
        scores.append(model.plausibility(model.embed(float_images(bank[c], device), contexts)))
    return torch.cat(scores)


def set_plausibility_floor(
    model: Connectivity, frames: Frames, banks: Banks, quantile: float
) -> dict[str, float]:
    """Sets the floor to the quantile of held-out reconstructions; returns how many prior samples pass."""
    floor = torch.quantile(bank_plausibility(model, frames, banks.held_out).double(), quantile)
    model.plausibility_floor.fill_(float(floor))
    passing = (bank_plausibility(model, frames, banks.samples) >= floor).double().mean()
    return {"plausibility_floor": round(float(floor), 4), "plausible_samples": round(float(passing), 4)}


def check_without_cvae(config: CpcConfig) -> None:
    """Without a CVAE there is nothing to hallucinate negatives or train the plausibility head from."""
    if config.hallucinated_negatives or config.plausibility_weight > 0:
        raise HtmError(
            "without a CVAE the connectivity model takes neither hallucinated negatives nor a plausibility "
            "head; pass --hallucinated-negatives 0 --plausibility-weight 0, or give a --cvae"
        )


def domain_alteration(domain: str, config: CpcConfig) -> Alter | None:
    """The domain's alteration when the config asks for altered negatives (None when it does not)."""
    if not config.altered_negatives:
        return None
    alter = domain_spec(domain).altered
    if alter is None:
        raise HtmError(f"the {domain} domain has no altered frames; leave --altered-negatives at 0")
    return alter


def domain_strata(dataset: ArtifactInfo, config: CpcConfig) -> Strata | None:
    """The domain's strata of frames when the config asks for balanced anchors (None when it does not)."""
    if not config.balanced_anchors:
        return None
    strata = domain_spec(dataset.domain).anchor_strata
    if strata is None:
        raise HtmError(
            f"the {dataset.domain} domain has no kinds of frame to balance; leave out --balanced-anchors"
        )
    return strata


def check_steps_ahead(dataset: ArtifactInfo, config: CpcConfig) -> None:
    with h5py.File(dataset.path, "r") as f:
        length = f["observations"].shape[2] - 1
    if config.min_k > length:
        raise HtmError(
            f"--min-k ({config.min_k}) exceeds the {length} steps of the dataset's trajectories; "
            "choose a smaller one"
        )


def train_cpc(
    store: Store,
    dataset: ArtifactInfo,
    cvae_info: ArtifactInfo | None,
    config: CpcConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
    memory: MemoryConfig = NO_BUDGET,
) -> StageOutcome:
    config = resolved(config, device.type)
    alter = domain_alteration(dataset.domain, config)
    strata = domain_strata(dataset, config)
    check_steps_ahead(dataset, config)
    window = plan_window(dataset, config.image_size, memory)
    spec = cpc_spec(dataset, cvae_info, config, seed, window)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size, window)
        anchors = None if strata is None else balanced_anchors(dataset.path, strata, config.min_k)
        cvae = None if cvae_info is None else prepare(load_cvae(cvae_info, device), config.precision)
        if cvae is None:
            check_without_cvae(config)
        elif cvae.hparams["image_size"] != config.image_size:
            raise HtmError(
                f"the CVAE works at {cvae.hparams['image_size']} px but --image-size is {config.image_size}; "
                "train both at the same size"
            )
        torch.manual_seed(seed)
        model = Connectivity(config.image_size, config.z_dim, config.channels).to(device)
        if cvae is not None and config.init_from_cvae and tuple(cvae.hparams["channels"]) == config.channels:
            model.init_encoder_from(cvae)
        prepare(model, config.precision)
        banks = None
        if cvae is not None and (config.hallucinated_negatives or config.plausibility_weight > 0):
            with autocast(config.precision, device):
                banks = make_banks(cvae, frames, config, seed, device)
        negatives = banks.samples if banks is not None and config.hallucinated_negatives else None
        plausibility_banks = banks if config.plausibility_weight > 0 else None
        step = cpc_step(model, frames, negatives, plausibility_banks, config, device, alter, anchors)
        result = train_stage(model, step, config, seed, work, "train-cpc", frames.at_update)
        work.summary = {
            "accuracy": round(held_out_accuracy(model, frames, negatives, config, device), 4),
            "resumed_from_epoch": result.resumed_from_epoch,
        }
        if alter is not None:
            with_altered = held_out_accuracy(model, frames, negatives, config, device, alter)
            work.summary["accuracy_with_altered"] = round(with_altered, 4)
        if plausibility_banks is not None:
            work.summary |= set_plausibility_floor(
                model, frames, plausibility_banks, config.plausibility_quantile
            )

        return model_writer(model, result)

    return run_stage(store, spec, compute, force=force)
