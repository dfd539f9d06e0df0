"""How far a context image lies from the training contexts: an out-of-distribution score for planning.

The CVAE's context encoder embeds the context image; the distance to the nearest training context's
embedding is divided by a scale calibrated on the training contexts themselves, each held out in turn (the
95th percentile of every training context's distance to its nearest other one). A context drawn like the
training contexts scores below 1; a score above `WARN_ABOVE` means the context looks like nothing the
networks were trained on, and its plan deserves no trust. It needs no training of its own: the CVAE and its
dataset are already in the store.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import h5py
import numpy as np
import torch

from artifacts.store import ArtifactInfo, Store
from stages.data.images import resize
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor

WARN_ABOVE = 1.0
"""Scores above this are warned about: farther from every training context than 95% of the training
contexts lie from their nearest other one. Held-out test contexts of the quick preset score at most 0.70."""
CALIBRATION_QUANTILE = 0.95


@dataclass(frozen=True)
class ContextOod:
    score: float
    """Nearest training distance over the calibration scale."""
    nearest: float
    """Distance of the context's embedding to the nearest training context's."""
    scale: float
    """The CALIBRATION_QUANTILE of held-out training contexts' nearest distances."""
    warn_above: float = WARN_ABOVE

    @property
    def unusual(self) -> bool:
        return self.score > self.warn_above

    def as_json(self) -> dict[str, float]:
        return {name: round(value, 4) for name, value in asdict(self).items()}


@torch.no_grad()
def context_embeddings(cvae: CVAE, images: np.ndarray, device: torch.device) -> torch.Tensor:
    """The CVAE context encoder's embedding of uint8 (N, H, W, 3) context images."""
    size = cvae.hparams["image_size"]
    return cvae.context_encoder(to_tensor(resize(images, size), device)).double().cpu()


def calibration_scale(training: torch.Tensor) -> float:
    """The quantile of each training embedding's distance to its nearest other one (leave-one-out)."""
    distances = torch.cdist(training, training)
    distances.fill_diagonal_(float("inf"))
    nearest = distances.min(dim=1).values
    return float(torch.quantile(nearest, CALIBRATION_QUANTILE))


def score_context(cvae: CVAE, context: np.ndarray, training: np.ndarray, device: torch.device) -> ContextOod:
    """The OOD score of one context image (H, W, 3) against the training context images (C, H, W, 3)."""
    size = cvae.hparams["image_size"]
    images = np.concatenate([resize(training, size), resize(context[None], size)])
    embedded = context_embeddings(cvae, images, device)
    train, query = embedded[:-1], embedded[-1:]
    scale = max(calibration_scale(train), 1e-12) if len(train) > 1 else 1.0
    nearest = float(torch.cdist(query, train).min())
    return ContextOod(score=nearest / scale, nearest=nearest, scale=scale)


def training_contexts(store: Store, cvae_info: ArtifactInfo) -> np.ndarray | None:
    """The context images of the dataset the CVAE was trained on, or None when it is not in the store."""
    dataset = store.input_of(cvae_info, "dataset")
    if dataset is None:
        return None
    with h5py.File(dataset.path, "r") as f:
        return np.asarray(f["contexts/images"][()])
