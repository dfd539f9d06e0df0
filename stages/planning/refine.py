"""Local refinement of a planning graph: more hallucinations where one edge of a plan is too long to follow,
instead of a denser graph everywhere."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from stages.core.config import ExecuteConfig
from stages.data.images import resize
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor, to_uint8


@dataclass
class Refiner:
    """Hallucinates images between two: decodes latents spread evenly along the segment between the
    posterior means of the two images, each moved by the prior's spread times `spread`."""

    cvae: CVAE
    context: torch.Tensor
    """The context image (1, 3, H, W) at the CVAE's resolution."""
    count: int
    spread: float
    generator: torch.Generator

    @classmethod
    def of(
        cls, cvae: CVAE, context_image: np.ndarray, config: ExecuteConfig, seed: int, device: torch.device
    ) -> Refiner:
        size = int(cvae.hparams["image_size"])
        context = to_tensor(resize(context_image, size)[None], device)
        generator = torch.Generator(device=device).manual_seed(seed)
        return cls(cvae, context, config.refine_nodes, config.refine_spread, generator)

    @torch.no_grad()
    def between(self, first: np.ndarray, second: np.ndarray) -> np.ndarray:
        """uint8 images (count, H, W, 3) of states between two uint8 images (H, W, 3)."""
        size = self.context.shape[-1]
        ends = to_tensor(resize(np.stack([first, second]), size), self.context.device)
        mu = self.cvae.latents_of(ends, self.context).float()
        along = torch.linspace(0.0, 1.0, self.count, device=mu.device)[:, None]
        noise = torch.randn(self.count, mu.shape[1], generator=self.generator, device=mu.device)
        spread = self.spread * self.cvae.prior_std(self.context).float()
        z = (1 - along) * mu[0] + along * mu[1] + spread * noise
        return to_uint8(self.cvae.decode_latents(z, self.context).float())
