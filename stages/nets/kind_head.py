"""A kind-of-frame classifier (arm: block held or lying free) on one image, which the controller reads to
keep to a plan's change of kind (`stages.control.kind_gate`)."""

from __future__ import annotations

import torch
from torch import nn

KIND_CHANNELS = (16, 32, 32)
"""Widths of the three stride-2 convolutions."""
KIND_HIDDEN = 64


class KindHead(nn.Module):
    """Images (B, 3, H, W) in [0, 1] -> (B, classes) logits of each image's kind of frame."""

    def __init__(self, image_size: int, classes: int) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        channels = 3
        for width in KIND_CHANNELS:
            layers += [nn.Conv2d(channels, width, 3, stride=2, padding=1), nn.ReLU()]
            channels = width
        side = image_size
        for _ in KIND_CHANNELS:
            side = (side + 1) // 2
        self.net = nn.Sequential(
            *layers,
            nn.Flatten(),
            nn.Linear(channels * side * side, KIND_HIDDEN),
            nn.ReLU(),
            nn.Linear(KIND_HIDDEN, classes),
        )

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.net(images).float()
