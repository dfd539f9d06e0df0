"""`htm train-classifier`: SPTM's connectivity classifier, trained with binary cross-entropy.

It has the energy model's form (an encoder g(o, c) and a bilinear logit z'^T W z) so that the two differ
only in their loss: positives are pairs of frames at most `within` steps apart in one trajectory, negatives
pairs of frames of the same context from two different trajectories.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core.config import ClassifierConfig
from stages.core.runner import StageOutcome, StageSpec
from stages.core.window import Window
from stages.data.datasets import Frames, float_images
from stages.nets.connectivity import Connectivity
from stages.nets.load import load_cvae
from stages.settings.specs import classifier_spec
from stages.training import distributed
from stages.training.classifier_flat import flat_problem
from stages.training.network_stage import NetworkRecipe, train_network
from stages.training.retry_seed import with_another_seed_if_failed
from stages.training.training_run import TrainingRun


@dataclass(frozen=True)
class Pairs:
    """Indices of n image pairs (context, trajectory and time of each end) and their labels (1 = close)."""

    context: np.ndarray
    first: tuple[np.ndarray, np.ndarray]
    second: tuple[np.ndarray, np.ndarray]
    label: np.ndarray

    def take(self, rows: slice) -> Pairs:
        return Pairs(
            self.context[rows],
            (self.first[0][rows], self.first[1][rows]),
            (self.second[0][rows], self.second[1][rows]),
            self.label[rows],
        )


def classifier_pairs(frames: Frames, rng: np.random.Generator, n: int, within: int) -> Pairs:
    """n // 2 positives (same trajectory, 1..within steps ahead) and the rest negatives (same context,
    another trajectory, any times)."""
    if frames.n_trajectories < 2:
        raise HtmError("the classifier's negatives need at least 2 trajectories per context; collect more")
    n_pos = n // 2
    c_pos, j_pos, t_pos, k = frames.sample_index(rng, n_pos, within)
    n_neg = n - n_pos
    c_neg = frames.sample_contexts(rng, n_neg)
    j_neg = rng.integers(frames.n_trajectories, size=n_neg)
    j_other = (j_neg + rng.integers(1, frames.n_trajectories, size=n_neg)) % frames.n_trajectories
    t_neg = rng.integers(frames.length + 1, size=n_neg)
    t_other = rng.integers(frames.length + 1, size=n_neg)
    return Pairs(
        context=np.concatenate([c_pos, c_neg]),
        first=(np.concatenate([j_pos, j_neg]), np.concatenate([t_pos, t_neg])),
        second=(np.concatenate([j_pos, j_other]), np.concatenate([t_pos + k, t_other])),
        label=np.concatenate([np.ones(n_pos), np.zeros(n_neg)]).astype(np.float32),
    )


def pair_logits(model: Connectivity, frames: Frames, pairs: Pairs, device: torch.device) -> torch.Tensor:
    c = pairs.context
    images = torch.cat([frames.observations[c, *pairs.first], frames.observations[c, *pairs.second]])
    contexts = float_images(frames.contexts[np.concatenate([c, c])], device)
    z = model.embed(float_images(images, device), contexts)
    z_from, z_to = z.chunk(2)
    return ((z_from @ model.W.T) * z_to).sum(1)


def classifier_step(
    model: Connectivity, frames: Frames, config: ClassifierConfig, device: torch.device
) -> Callable[[np.random.Generator, float], torch.Tensor]:
    def step(rng: np.random.Generator, fraction: float) -> torch.Tensor:
        mine = distributed.share(config.batch_size, "--batch-size")
        pairs = classifier_pairs(frames, rng, config.batch_size, config.within).take(mine)
        label = torch.from_numpy(pairs.label).to(device)
        return F.binary_cross_entropy_with_logits(pair_logits(model, frames, pairs, device).float(), label)

    return step


@torch.no_grad()
def held_out_accuracy(
    model: Connectivity, frames: Frames, config: ClassifierConfig, device: torch.device
) -> float:
    pairs = classifier_pairs(frames, np.random.default_rng(777), 512, config.within)
    predicted = (pair_logits(model, frames, pairs, device) > 0).cpu().numpy()
    return float(np.mean(predicted == pairs.label.astype(bool)))


def initial_encoder(cvae_info: ArtifactInfo | None, config: ClassifierConfig) -> ArtifactInfo | None:
    """The CVAE whose posterior encoder the classifier starts from, when one fits (else None)."""
    if cvae_info is None or not config.init_from_cvae:
        return None
    fits = int(cvae_info.params["image_size"]) == config.image_size
    return cvae_info if fits and tuple(cvae_info.params["channels"]) == config.channels else None


def classifier_recipe(cvae_info: ArtifactInfo | None) -> NetworkRecipe[Connectivity]:
    """The classifier's stage, its encoder started from `cvae_info` where that fits the config."""

    def spec(dataset: ArtifactInfo, config: ClassifierConfig, seed: int, window: Window | None) -> StageSpec:
        return classifier_spec(dataset, initial_encoder(cvae_info, config), config, seed, window)

    def build(config: ClassifierConfig, frames: Frames, device: torch.device) -> Connectivity:
        model = Connectivity(config.image_size, config.z_dim, config.channels).to(device)
        init = initial_encoder(cvae_info, config)
        if init is not None:
            model.init_encoder_from(load_cvae(init, device))
        return model

    def summary(
        model: Connectivity, frames: Frames, config: ClassifierConfig, device: torch.device
    ) -> dict[str, float]:
        return {"accuracy": round(held_out_accuracy(model, frames, config, device), 4)}

    return NetworkRecipe("train-classifier", spec, build, classifier_step, summary)


def train_classifier(
    run: TrainingRun, dataset: ArtifactInfo, cvae_info: ArtifactInfo | None, config: ClassifierConfig
) -> StageOutcome:
    """The classifier of the run's seed; where that one is flat (`flat_problem`), the one of seed
    seed + RETRY_SEED_OFFSET, trained once more."""
    recipe = classifier_recipe(cvae_info)
    return with_another_seed_if_failed(
        train_network(recipe, run, dataset, config),
        run,
        lambda summary: flat_problem(config, summary),
        lambda retry: train_network(recipe, retry, dataset, config),
        f"train-classifier: seed {run.seed}'s classifier is flat",
    )
