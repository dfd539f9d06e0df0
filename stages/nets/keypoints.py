"""A keypoint encoder: a shallow trunk that keeps resolution, then a spatial softmax whose expected (x, y) per
feature map are the features (after Finn et al.'s deep spatial autoencoder), for networks that must see where
a small object lies."""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from stages.core.config import EncoderConfig
from stages.nets.layers import conv_trunk, trunk_features

ENCODERS = ("conv", "keypoints", "both")
"""`conv`: stride-2 convolutions and a linear layer over the flattened map; `keypoints`: `KeypointEncoder`;
`both`: `KeypointsBesideConv`."""

DEFAULT_KEYPOINT_CHANNELS = EncoderConfig.keypoint_channels


def coordinate_grid(height: int, width: int, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """(ys, xs), each (height * width,), in [-1, 1], row-major over the map."""
    ys = torch.linspace(-1.0, 1.0, height, device=device)
    xs = torch.linspace(-1.0, 1.0, width, device=device)
    grid_y, grid_x = torch.meshgrid(ys, xs, indexing="ij")
    return grid_y.reshape(-1), grid_x.reshape(-1)


class SpatialSoftmax(nn.Module):
    """Feature maps (B, C, H, W) -> (B, 2K): the expected (x, y) of each of K learned maps under a softmax
    over its pixels, with a learned temperature."""

    def __init__(self, in_channels: int, keypoints: int) -> None:
        super().__init__()
        self.maps = nn.Conv2d(in_channels, keypoints, 1)
        self.log_temperature = nn.Parameter(torch.zeros(()))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        maps = self.maps(x).float()
        b, k, h, w = maps.shape
        attention = F.softmax(maps.reshape(b, k, h * w) / self.log_temperature.exp(), dim=-1)
        ys, xs = coordinate_grid(h, w, maps.device)
        return torch.cat([attention @ xs, attention @ ys], dim=-1)


def add_coordinates(x: torch.Tensor) -> torch.Tensor:
    """(B, C, H, W) -> (B, C + 2, H, W) with each pixel's x and y in [-1, 1] as two more channels."""
    b, _, h, w = x.shape
    ys, xs = coordinate_grid(h, w, x.device)
    grid = torch.stack([xs, ys]).view(1, 2, h, w).to(x.dtype).expand(b, -1, -1, -1)
    return torch.cat([x, grid], dim=1)


def keypoint_trunk(in_channels: int, channels: tuple[int, ...]) -> nn.Sequential:
    """3 x 3 convolutions, the first at full resolution, the second of stride 2, the rest of stride 1: the
    map stays at half the image's side, so an object of two pixels still moves the keypoints."""
    layers: list[nn.Module] = []
    for i, width in enumerate(channels):
        layers += [nn.Conv2d(in_channels, width, 3, stride=2 if i == 1 else 1, padding=1), nn.LeakyReLU(0.2)]
        in_channels = width
    return nn.Sequential(*layers)


class KeypointEncoder(nn.Module):
    """Images (B, C, H, W) in [0, 1] -> vectors (B, out_dim) through keypoints: coordinate channels, the
    shallow trunk, a spatial softmax over `keypoints` maps and a two-layer head on their positions."""

    def __init__(self, in_channels: int, channels: tuple[int, ...], keypoints: int, out_dim: int) -> None:
        super().__init__()
        self.trunk = keypoint_trunk(in_channels + 2, channels)
        self.softmax = SpatialSoftmax(channels[-1], keypoints)
        self.head = nn.Sequential(nn.Linear(2 * keypoints, 256), nn.LeakyReLU(0.2), nn.Linear(256, out_dim))

    def keypoints(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 2K): the x coordinates of the K keypoints, then their y coordinates, in [-1, 1]."""
        return self.softmax(self.trunk(add_coordinates(x)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.keypoints(x).to(x.dtype))


class KeypointsBesideConv(nn.Module):
    """Images (B, C, H, W) in [0, 1] -> vectors (B, out_dim) from two views side by side: the flattened map of
    stride-2 convolutions (the scene's layout: walls, the hand) and the keypoints' positions (where a small
    object lies), joined by one linear layer. `trunk` has the shape of `ConvEncoder.trunk`, so it can start
    from a trained CVAE's posterior."""

    def __init__(
        self,
        in_channels: int,
        image_size: int,
        channels: tuple[int, ...],
        keypoint_channels: tuple[int, ...],
        keypoints: int,
        out_dim: int,
    ) -> None:
        super().__init__()
        self.trunk = conv_trunk(in_channels, channels)
        self.points = KeypointEncoder(in_channels, keypoint_channels, keypoints, out_dim)
        self.head = nn.Linear(trunk_features(image_size, channels) + out_dim, out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(torch.cat([self.trunk(x), self.points(x)], dim=1))
