"""The inverse model a = pi(o, o_target, c)."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from stages.nets.keypoints import DEFAULT_KEYPOINT_CHANNELS, ENCODERS, KeypointEncoder, KeypointsBesideConv
from stages.nets.kind_head import KindHead
from stages.nets.layers import conv_trunk, trunk_features

HIDDEN = 256


class InverseModel(nn.Module):
    """a = pi(o, o_target, c), bounded to the domain's action range.

    With ``bins`` the head scores that many evenly spaced values of each action dimension and the model
    acts on the most likely one; without, it outputs the action itself. The `keypoints` encoder sees the
    three images through a spatial softmax (`stages.nets.keypoints`) instead of stride-2 convolutions.
    With ``history`` it also sees the observation one step before o, from which an agent's motion shows.
    With ``kind_classes`` it also holds a `KindHead` that tells an image's kind of frame (`kinds`).
    """

    def __init__(
        self,
        image_size: int,
        channels: tuple[int, ...],
        action_dim: int,
        action_bound: float,
        bins: int = 0,
        encoder: str = "conv",
        keypoints: int = 32,
        history: int = 0,
        keypoint_channels: tuple[int, ...] = DEFAULT_KEYPOINT_CHANNELS,
        kind_classes: int = 0,
    ) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {
            "image_size": image_size,
            "channels": list(channels),
            "action_dim": action_dim,
            "action_bound": action_bound,
            **({"bins": bins} if bins else {}),
            **({"encoder": encoder, "keypoints": keypoints} if encoder != "conv" else {}),
            **({"history": history} if history else {}),
            **({"keypoint_channels": list(keypoint_channels)} if encoder == "both" else {}),
            **({"kind_classes": kind_classes} if kind_classes else {}),
        }
        self.history = history
        self.trunk, features = _trunk(
            3 * (3 + history), image_size, channels, encoder, keypoints, keypoint_channels
        )
        self.head = nn.Sequential(
            nn.Linear(features, HIDDEN),
            nn.LeakyReLU(0.2),
            nn.Linear(HIDDEN, action_dim * max(bins, 1)),
        )
        self.kind_head = KindHead(image_size, kind_classes) if kind_classes else None
        self.action_bound, self.action_dim, self.bins = action_bound, action_dim, bins
        self.values: torch.Tensor
        self.register_buffer(
            "values", torch.linspace(-action_bound, action_bound, max(bins, 1)), persistent=False
        )

    def logits(
        self,
        obs: torch.Tensor,
        target: torch.Tensor,
        context: torch.Tensor,
        previous: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """(n, action_dim, max(bins, 1)): the binned head's scores, or the unbounded action if not binned.
        `previous` (the observation a step before, o itself where there is none) is read with `history`."""
        images = [obs, target, context]
        if self.history:
            images.append(obs if previous is None else previous)
        x = self.trunk(torch.cat(images, dim=1))
        return self.head(x).float().view(len(obs), self.action_dim, -1)

    def forward(
        self,
        obs: torch.Tensor,
        target: torch.Tensor,
        context: torch.Tensor,
        previous: torch.Tensor | None = None,
    ) -> torch.Tensor:
        out = self.logits(obs, target, context, previous)
        if self.bins:
            return self.values[out.argmax(-1)]
        return self.action_bound * torch.tanh(out[..., 0])

    def kinds(self, images: torch.Tensor) -> torch.Tensor:
        """(n,) int: the kind of frame of each image (n, 3, h, w), by the kind head."""
        if self.kind_head is None:
            raise ValueError("this inverse model has no kind head; train it with --kind-head")
        return self.kind_head(images).argmax(-1)

    def bin_of(self, actions: torch.Tensor) -> torch.Tensor:
        """Index of the value nearest to each action component."""
        step = 2 * self.action_bound / (self.bins - 1)
        return ((actions + self.action_bound) / step).round().long().clamp(0, self.bins - 1)


def _trunk(
    inputs: int,
    image_size: int,
    channels: tuple[int, ...],
    encoder: str,
    keypoints: int,
    keypoint_channels: tuple[int, ...],
) -> tuple[nn.Module, int]:
    """The network that turns the stacked images (`inputs` channels) into features, and how many it gives."""
    if encoder == "keypoints":
        return KeypointEncoder(inputs, channels, keypoints, HIDDEN), HIDDEN
    if encoder == "both":
        return KeypointsBesideConv(inputs, image_size, channels, keypoint_channels, keypoints, HIDDEN), HIDDEN
    if encoder == "conv":
        return conv_trunk(inputs, channels), trunk_features(image_size, channels)
    raise ValueError(f"unknown encoder {encoder!r}; choose one of {', '.join(ENCODERS)}")
