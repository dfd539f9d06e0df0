"""The inverse model a = pi(o, o_target, c)."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from stages.nets.layers import conv_trunk, trunk_features


class InverseModel(nn.Module):
    """a = pi(o, o_target, c), bounded to the domain's action range.

    With ``bins`` the head scores that many evenly spaced values of each action dimension and the model
    acts on the most likely one; without, it outputs the action itself.
    """

    def __init__(
        self, image_size: int, channels: tuple[int, ...], action_dim: int, action_bound: float, bins: int = 0
    ) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {
            "image_size": image_size,
            "channels": list(channels),
            "action_dim": action_dim,
            "action_bound": action_bound,
            **({"bins": bins} if bins else {}),
        }
        self.trunk = conv_trunk(9, channels)
        self.head = nn.Sequential(
            nn.Linear(trunk_features(image_size, channels), 256),
            nn.LeakyReLU(0.2),
            nn.Linear(256, action_dim * max(bins, 1)),
        )
        self.action_bound, self.action_dim, self.bins = action_bound, action_dim, bins
        self.values: torch.Tensor
        self.register_buffer(
            "values", torch.linspace(-action_bound, action_bound, max(bins, 1)), persistent=False
        )

    def logits(self, obs: torch.Tensor, target: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """(n, action_dim, max(bins, 1)): the binned head's scores, or the unbounded action if not binned."""
        x = self.trunk(torch.cat([obs, target, context], dim=1))
        return self.head(x).float().view(len(obs), self.action_dim, -1)

    def forward(self, obs: torch.Tensor, target: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        out = self.logits(obs, target, context)
        if self.bins:
            return self.values[out.argmax(-1)]
        return self.action_bound * torch.tanh(out[..., 0])

    def bin_of(self, actions: torch.Tensor) -> torch.Tensor:
        """Index of the value nearest to each action component."""
        step = 2 * self.action_bound / (self.bins - 1)
        return ((actions + self.action_bound) / step).round().long().clamp(0, self.bins - 1)
