"""The sensitivity figures: the rank of a true successor among its changed copies."""

from __future__ import annotations

import numpy as np
import torch

from stages.core.config import CpcConfig
from stages.data.datasets import Frames, float_images
from stages.nets.connectivity import Connectivity
from stages.training.cpc_sensitivity import ANCHORS, COPIES, SEED, sensitivity, successor_ranks

CONFIG = CpcConfig(image_size=8, z_dim=4, channels=(4,), min_k=1, max_k=2)


def random_frames(contexts: int = 2, trajectories: int = 3, length: int = 6) -> Frames:
    g = torch.Generator().manual_seed(0)
    observations = torch.randint(0, 256, (contexts, trajectories, length + 1, 3, 8, 8), generator=g)
    context_images = torch.randint(0, 256, (contexts, 3, 8, 8), generator=g)
    return Frames(observations.to(torch.uint8), context_images.to(torch.uint8), torch.zeros(1), {})


def model() -> Connectivity:
    torch.manual_seed(1)
    return Connectivity(8, 4, (4,)).eval()


def noisy(images: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return rng.integers(0, 256, images.shape).astype(np.uint8)


def test_ranks_count_the_copies_that_score_at_least_the_successor() -> None:
    frames, energy = random_frames(), model()
    ranks = successor_ranks(energy, frames, CONFIG, noisy, np.random.default_rng(SEED))
    rng = np.random.default_rng(SEED)
    c, j, t, k = frames.sample_index(rng, ANCHORS, CONFIG.max_k, CONFIG.min_k)
    positives = frames.observations[c, j, t + k]
    copies = torch.from_numpy(noisy(positives.repeat_interleave(COPIES, 0).permute(0, 2, 3, 1).numpy(), rng))
    copies = copies.permute(0, 3, 1, 2)
    with torch.no_grad():
        for n in range(0, ANCHORS, 37):
            context = float_images(frames.contexts[c[n]][None], torch.device("cpu"))
            z = energy.embed(float_images(frames.observations[c[n], j[n], t[n]][None], "cpu"), context)
            candidates = torch.cat([positives[n][None], copies[n * COPIES : (n + 1) * COPIES]])
            zc = energy.embed(float_images(candidates, "cpu"), context.expand(len(candidates), -1, -1, -1))
            scores = energy.log_scores(z, zc)[0]
            assert ranks[n] == 1 + int((scores[1:] >= scores[0] - 1e-5).sum())
    assert ranks.min() >= 1 and ranks.max() <= 1 + COPIES and len(ranks) == ANCHORS


def test_copies_that_change_nothing_give_no_figure_and_the_figures_are_a_fixed_draw() -> None:
    frames, energy = random_frames(), model()
    unchanged = sensitivity(energy, frames, CONFIG, {"same": lambda images, rng: images})
    assert unchanged == {}
    first = sensitivity(energy, frames, CONFIG, {"noise": noisy})
    assert first == sensitivity(energy, frames, CONFIG, {"noise": noisy})
    assert 0.0 <= first["sensitivity_noise"] <= 1.0 and 1.0 <= first["sensitivity_noise_rank"] <= 1 + COPIES
