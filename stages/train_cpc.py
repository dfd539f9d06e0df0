"""`htm train-cpc`: the contrastive energy model f(o, o') = exp(z'^T W z) that scores feasible transitions."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from torch.nn import functional as F

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages import progress
from stages.config import CpcConfig
from stages.data import Frames, float_images, load_frames
from stages.models import load_cvae
from stages.nets import CVAE, Connectivity
from stages.runner import StageOutcome, Work, Writer, run_stage
from stages.specs import cpc_spec
from stages.training import model_writer, train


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
            bank.append((images * 255).round().to(torch.uint8).cpu())
            advance()
    return torch.stack(bank)


def contrastive_logits(
    model: Connectivity,
    frames: Frames,
    bank: torch.Tensor | None,
    config: CpcConfig,
    rng: np.random.Generator,
    device: torch.device,
) -> torch.Tensor:
    """(G, P, P + M + H) logits: each anchor against its positive, the other anchors' positives, extra
    frames of its context and hallucinations of its context. The positive of anchor p is column p."""
    G, P, M = config.contexts_per_batch, config.anchors_per_context, config.negatives
    H = config.hallucinated_negatives if bank is not None else 0
    c = rng.choice(frames.n_contexts, G, replace=frames.n_contexts < G)
    cc = np.repeat(c, P)
    _, j, t, k = frames.sample_index(rng, G * P, config.max_k, config.min_k)
    _, jn, tn, _ = frames.sample_index(rng, G * M, 1)
    parts = [
        frames.observations[cc, j, t],
        frames.observations[cc, j, t + k],
        frames.observations[np.repeat(c, M), jn, tn],
    ]
    if bank is not None and H:
        parts.append(bank[np.repeat(c, H), rng.integers(bank.shape[1], size=G * H)])
    images = float_images(torch.cat(parts), device)
    counts = [P, P, M] + ([H] if H else [])
    contexts = float_images(torch.cat([frames.contexts[np.repeat(c, n)] for n in counts]), device)
    z = model.embed(images, contexts)
    chunks = torch.split(z, [G * n for n in counts])
    anchors, *candidates = (chunk.view(G, -1, chunk.shape[-1]) for chunk in chunks)
    return torch.einsum("gpz,gqz->gpq", anchors @ model.W.T, torch.cat(candidates, dim=1))


def cpc_step(
    model: Connectivity, frames: Frames, bank: torch.Tensor | None, config: CpcConfig, device: torch.device
) -> Callable[[np.random.Generator, float], float]:
    def step(rng: np.random.Generator, fraction: float) -> float:
        logits = contrastive_logits(model, frames, bank, config, rng, device)
        G, P, _ = logits.shape
        labels = torch.arange(P, device=device).repeat(G)
        loss = F.cross_entropy(logits.reshape(G * P, -1), labels)
        loss.backward()
        return float(loss.detach())

    return step


@torch.no_grad()
def held_out_accuracy(
    model: Connectivity, frames: Frames, bank: torch.Tensor | None, config: CpcConfig, device: torch.device
) -> float:
    """How often the positive outscores every negative, over a fixed set of batches."""
    rng = np.random.default_rng(54321)
    hits = total = 0
    for _ in range(8):
        logits = contrastive_logits(model, frames, bank, config, rng, device)
        hits += int((logits.argmax(-1) == torch.arange(logits.shape[1], device=device)).sum())
        total += logits.shape[0] * logits.shape[1]
    return hits / total


def train_cpc(
    store: Store,
    dataset: ArtifactInfo,
    cvae_info: ArtifactInfo,
    config: CpcConfig,
    seed: int,
    device: torch.device,
    force: bool = False,
) -> StageOutcome:
    spec = cpc_spec(dataset, cvae_info, config, seed)

    def compute(work: Work) -> Writer:
        frames = load_frames(dataset, config.image_size)
        cvae = load_cvae(cvae_info, device)
        if cvae.hparams["image_size"] != config.image_size:
            raise HtmError(
                f"the CVAE works at {cvae.hparams['image_size']} px but --image-size is {config.image_size}; "
                "train both at the same size"
            )
        torch.manual_seed(seed)
        model = Connectivity(config.image_size, config.z_dim, config.channels).to(device)
        if config.init_from_cvae and tuple(cvae.hparams["channels"]) == config.channels:
            model.init_encoder_from(cvae)
        bank = None
        if config.hallucinated_negatives:
            bank = hallucination_bank(cvae, frames, config.samples_per_context, seed, device)
        result = train(
            model,
            cpc_step(model, frames, bank, config, device),
            epochs=config.epochs,
            batches_per_epoch=config.batches_per_epoch,
            lr=config.lr,
            seed=seed,
            work_dir=work.work_dir,
            label="train-cpc",
        )
        work.resumed = result.resumed_from_epoch > 0
        work.summary = {
            "accuracy": round(held_out_accuracy(model, frames, bank, config, device), 4),
            "resumed_from_epoch": result.resumed_from_epoch,
        }

        return model_writer(model, result)

    return run_stage(store, spec, compute, force=force)
