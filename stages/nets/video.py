"""The action-conditioned video predictor of Visual Foresight.

One observed frame and the context image are encoded into a latent vector; a residual network moves it one
action at a time, and the CVAE's kind of decoder paints each predicted frame over the context image. Rolling
out in the latent space and decoding only the frames that are needed keeps the cross-entropy method's
thousands of rollouts cheap on a CPU.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from stages.nets.layers import ContextDecoder, ConvEncoder

CONTEXT_DIM = 64
HIDDEN = 256


class VideoPredictor(nn.Module):
    def __init__(
        self,
        image_size: int,
        channels: tuple[int, ...],
        action_dim: int,
        action_bound: float,
        latent_dim: int,
    ):
        super().__init__()
        self.hparams: dict[str, Any] = {
            "image_size": image_size,
            "channels": list(channels),
            "action_dim": action_dim,
            "action_bound": action_bound,
            "latent_dim": latent_dim,
        }
        self.action_bound = action_bound
        self.encoder = ConvEncoder(6, image_size, channels, latent_dim)
        self.context_encoder = ConvEncoder(3, image_size, channels, CONTEXT_DIM)
        self.transition = nn.Sequential(
            nn.Linear(latent_dim + CONTEXT_DIM + action_dim, HIDDEN),
            nn.LeakyReLU(0.2),
            nn.Linear(HIDDEN, HIDDEN),
            nn.LeakyReLU(0.2),
            nn.Linear(HIDDEN, latent_dim),
        )
        self.decoder = ContextDecoder(latent_dim, CONTEXT_DIM, image_size, channels)

    def encode(self, obs: torch.Tensor, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(z, context features) of frames and their context images (B, 3, H, W)."""
        return self.encoder(torch.cat([obs, context], dim=1)), self.context_encoder(context)

    def step(self, z: torch.Tensor, action: torch.Tensor, h_context: torch.Tensor) -> torch.Tensor:
        return z + self.transition(torch.cat([z, h_context, action / self.action_bound], dim=1))

    def decode(self, z: torch.Tensor, h_context: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        return self.decoder(z, h_context, context)

    def forward(self, obs: torch.Tensor, context: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """Frames (B, T, 3, H, W) after each of the actions (B, T, action_dim), from obs and context."""
        z, h_context = self.encode(obs, context)
        frames = []
        for t in range(actions.shape[1]):
            z = self.step(z, actions[:, t], h_context)
            frames.append(self.decode(z, h_context, context))
        return torch.stack(frames, dim=1)

    @torch.no_grad()
    def final_frames(self, obs: torch.Tensor, context: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """The frame (S, 3, H, W) after each of S action sequences (S, T, action_dim), from one observation
        and its context (1, 3, H, W)."""
        z, h_context = self.encode(obs, context)
        n = len(actions)
        z, h_context = z.expand(n, -1), h_context.expand(n, -1)
        for t in range(actions.shape[1]):
            z = self.step(z, actions[:, t], h_context)
        return self.decode(z, h_context, context.expand(n, -1, -1, -1))
