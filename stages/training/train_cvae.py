"""`htm train-cvae`: the conditional VAE p(o | c) that hallucinates observations of a context."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core import progress
from stages.core.config import CONDITIONS, CvaeConfig
from stages.core.precision import resolved
from stages.core.runner import StageOutcome
from stages.data.datasets import Frames, float_images
from stages.nets.cvae import CVAE
from stages.nets.factory import DECODERS, make_cvae
from stages.nets.layers import foreground_weights
from stages.nets.object_cvae import BACKGROUND_FRAMES, ObjectCVAE
from stages.settings.specs import cvae_spec
from stages.training import distributed
from stages.training.cvae_collapse import collapse_problem, float32_retry, judged_problem
from stages.training.network_stage import NetworkRecipe, train_network
from stages.training.retry_seed import with_another_seed_if_failed
from stages.training.training_run import TrainingRun


def condition_images(
    frames: Frames, c: np.ndarray, j: np.ndarray, config: CvaeConfig, device: torch.device
) -> torch.Tensor:
    """What the CVAE is conditioned on for frames of contexts ``c`` and trajectories ``j``: the context
    image, or (`first-frame`) the trajectory's first frame."""
    if config.condition == "first-frame":
        return float_images(frames.observations[c, j, 0], device)
    return float_images(frames.contexts[c], device)


def cvae_step(
    model: CVAE, frames: Frames, config: CvaeConfig, device: torch.device
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    """One update's loss: Gaussian NLL plus KL; during `kl_warmup` the KL weight ramps up from 0 and
    `free_bits` per dimension go unpenalised, so the decoder learns to use z before the prior pulls on it."""

    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        c, j, t, _ = frames.sample_index(rng, config.batch_size, max_ahead=1)
        mine = distributed.share(config.batch_size, "--batch-size")
        c, j, t = c[mine], j[mine], t[mine]
        obs = float_images(frames.observations[c, j, t], device)
        context = condition_images(frames, c, j, config, device)
        weights = foreground_weights(obs, context, config.foreground_weight)
        nll, kl = model.losses(obs, context, config.sigma, weights)
        warming = fraction < config.kl_warmup
        beta = fraction / config.kl_warmup if warming else 1.0
        free = config.free_bits if warming else 0.0
        return nll.mean() + beta * kl.mean(0).clamp(min=free).sum()

    return step


@torch.no_grad()
def held_out_metrics(
    model: CVAE, frames: Frames, config: CvaeConfig, device: torch.device
) -> dict[str, float]:
    rng = np.random.default_rng(12345)
    c, j, t, _ = frames.sample_index(rng, 256, max_ahead=1)
    obs = float_images(frames.observations[c, j, t], device)
    context = condition_images(frames, c, j, config, device)
    nll, kl = model.losses(obs, context, config.sigma)
    mse = float(nll.mean()) * 2 * config.sigma**2 / obs[0].numel()
    return {"recon_mse": round(mse, 6), "kl": round(float(kl.sum(1).mean()), 4)}


def background_sample(frames: Frames, device: torch.device) -> torch.Tensor:
    """Up to BACKGROUND_FRAMES training context images, the same ones for a given dataset."""
    n = len(frames.contexts)
    chosen = np.random.default_rng(0).choice(n, size=min(n, BACKGROUND_FRAMES), replace=False)
    return float_images(frames.contexts[np.sort(chosen)], device)


def new_cvae(config: CvaeConfig, frames: Frames, device: torch.device) -> CVAE:
    model = make_cvae(
        config.image_size,
        config.latent_dim,
        config.channels,
        config.decoder,
        config.decoder_width,
        config.mix_kernel,
    ).to(device)
    if isinstance(model, ObjectCVAE):
        model.set_background(background_sample(frames, device))
    return model


CVAE_RECIPE = NetworkRecipe("train-cvae", cvae_spec, new_cvae, cvae_step, held_out_metrics)


def train_cvae(run: TrainingRun, dataset: ArtifactInfo, config: CvaeConfig) -> StageOutcome:
    if config.decoder not in DECODERS:
        raise HtmError(f"unknown --decoder {config.decoder!r}; choose one of {', '.join(DECODERS)}")
    if config.condition not in CONDITIONS:
        raise HtmError(f"unknown --condition {config.condition!r}; choose one of {', '.join(CONDITIONS)}")
    if config.mix_kernel % 2 == 0:
        raise HtmError(f"--mix-kernel must be odd (1, 3, 5 ...), not {config.mix_kernel}")
    if config.decoder != "paint" and (config.decoder_width or config.mix_kernel != 3):
        raise HtmError("--decoder-width and --mix-kernel shape the paint decoder; pass --decoder paint")
    if config.condition == "first-frame" and config.decoder != "paint":
        raise HtmError("--condition first-frame needs --decoder paint; pass --decoder paint")
    config = resolved(config, run.device.type)
    outcome = train_network(CVAE_RECIPE, run, dataset, config)
    retry = float32_retry(config, outcome.info.summary)
    if retry is not None:
        progress.warn(str(collapse_problem(outcome.info.summary, "training it again in float32")))
        config = retry
        outcome = train_network(CVAE_RECIPE, run, dataset, config)
    return with_another_seed_if_failed(
        outcome,
        run,
        lambda summary: judged_problem(config, summary, advice=None),
        lambda retry: train_network(CVAE_RECIPE, retry, dataset, config),
        f"train-cvae: seed {run.seed}'s CVAE collapsed",
    )
