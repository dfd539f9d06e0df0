"""Local refinement of a planning graph: more hallucinations where one edge of a plan is too long to follow,
instead of a denser graph everywhere."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import torch

from stages.core.config import ExecuteConfig
from stages.data.images import resize
from stages.nets.cvae import CVAE
from stages.nets.layers import to_tensor, to_uint8
from stages.planning.planner import Planner


class NodeSource(Protocol):
    def nodes_for(
        self, first: np.ndarray, second: np.ndarray, planner: Planner, count: int = 0
    ) -> np.ndarray:
        """uint8 images (at most count, H, W, 3) for the way from `first` to `second` of `planner`
        (``count`` 0: the source's own number)."""
        ...


@dataclass
class Refiner:
    """Hallucinates images for the edge between two: with no `draws`, decodes latents spread evenly along
    the segment between the posterior means of the two images, each moved by the prior's spread times
    `spread`; with `draws`, draws that many images from p(o | c) and keeps the `count` that the energy model
    links most strongly from the first or to the second."""

    cvae: CVAE
    context: torch.Tensor
    """The context image (1, 3, H, W) at the CVAE's resolution."""
    count: int
    spread: float
    generator: torch.Generator
    draws: int = 0

    @classmethod
    def of(
        cls, cvae: CVAE, context_image: np.ndarray, config: ExecuteConfig, seed: int, device: torch.device
    ) -> Refiner:
        size = int(cvae.hparams["image_size"])
        context = to_tensor(resize(context_image, size)[None], device)
        generator = torch.Generator(device=device).manual_seed(seed)
        return cls(cvae, context, config.refine_nodes, config.refine_spread, generator, config.refine_draws)

    def nodes_for(
        self, first: np.ndarray, second: np.ndarray, planner: Planner, count: int = 0
    ) -> np.ndarray:
        """uint8 images (at most count, H, W, 3) for the edge from `first` to `second` of `planner`."""
        count = count or self.count
        if not self.draws:
            return self.between(first, second, count)
        return self.linked_draws(first, second, planner, count)

    @torch.no_grad()
    def linked_draws(self, first: np.ndarray, second: np.ndarray, planner: Planner, count: int) -> np.ndarray:
        drawn = to_uint8(self.cvae.sample(self.context, self.draws, self.generator).float())
        link = torch.maximum(*planner.links(planner.embed(drawn), first, second))
        return drawn[torch.argsort(link, descending=True)[:count].cpu().numpy()]

    @torch.no_grad()
    def between(self, first: np.ndarray, second: np.ndarray, count: int = 0) -> np.ndarray:
        """uint8 images (count, H, W, 3; 0: the refiner's own) of states between two uint8 (H, W, 3)."""
        count = count or self.count
        size = self.context.shape[-1]
        ends = to_tensor(resize(np.stack([first, second]), size), self.context.device)
        mu = self.cvae.latents_of(ends, self.context).float()
        along = torch.linspace(0.0, 1.0, count, device=mu.device)[:, None]
        noise = torch.randn(count, mu.shape[1], generator=self.generator, device=mu.device)
        spread = self.spread * self.cvae.prior_std(self.context).float()
        z = (1 - along) * mu[0] + along * mu[1] + spread * noise
        return to_uint8(self.cvae.decode_latents(z, self.context).float())
