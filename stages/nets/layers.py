"""Building blocks shared by the networks: convolutional trunks, the context decoder, tensors from images."""

from __future__ import annotations

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

LOGVAR_RANGE = (-8.0, 4.0)


def conv_trunk(in_channels: int, channels: tuple[int, ...]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for width in channels:
        layers += [nn.Conv2d(in_channels, width, 4, stride=2, padding=1), nn.LeakyReLU(0.2)]
        in_channels = width
    return nn.Sequential(*layers, nn.Flatten())


def trunk_features(image_size: int, channels: tuple[int, ...]) -> int:
    side = image_size // 2 ** len(channels)
    if side < 1 or image_size % 2 ** len(channels):
        raise ValueError(f"image size {image_size} does not halve {len(channels)} times")
    return channels[-1] * side * side


class ConvEncoder(nn.Module):
    """Images (B, C, H, W) in [0, 1] -> vectors (B, out_dim)."""

    def __init__(self, in_channels: int, image_size: int, channels: tuple[int, ...], out_dim: int) -> None:
        super().__init__()
        self.trunk = conv_trunk(in_channels, channels)
        self.head = nn.Linear(trunk_features(image_size, channels), out_dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(x))


class ContextDecoder(nn.Module):
    """(z, context features, context image) -> image mean in [0, 1].

    The decoder paints a foreground (colour and opacity per pixel) over the context image, so the static
    scene is right from the first update and the likelihood's gradient goes to what moves.
    """

    def __init__(
        self,
        latent_dim: int,
        context_dim: int,
        image_size: int,
        channels: tuple[int, ...],
        top_width: int = 0,
        mix_kernel: int = 3,
    ) -> None:
        """`top_width`: channels at full resolution (0: the first of `channels`); `mix_kernel`: side of
        the convolution over the features and the context image there."""
        super().__init__()
        widths = tuple(reversed(channels))
        top = top_width or widths[-1]
        self.side = image_size // 2 ** len(channels)
        self.widths = widths
        self.fc = nn.Linear(latent_dim + context_dim, widths[0] * self.side * self.side)
        ups: list[nn.Module] = []
        for w_in, w_out in zip(widths, (*widths[1:], top), strict=True):
            ups += [nn.ConvTranspose2d(w_in, w_out, 4, stride=2, padding=1), nn.LeakyReLU(0.2)]
        self.up = nn.Sequential(*ups)
        paint = nn.Conv2d(top, 4, 3, padding=1)
        nn.init.constant_(paint.bias[:1], -3.0)  # type: ignore[index]
        mix = nn.Conv2d(top + 3, top, mix_kernel, padding=mix_kernel // 2)
        self.out = nn.Sequential(mix, nn.LeakyReLU(0.2), paint)

    def forward(self, z: torch.Tensor, h_context: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """`context`: one image per sample (B, 3, H, W), or one shared by all of them (1, 3, H, W)."""
        x = self.fc(torch.cat([z, h_context], dim=1)).view(-1, self.widths[0], self.side, self.side)
        x = self.up(x)
        mix, act, paint = self.out
        if len(context) == 1 < len(x) and x.dtype != torch.float32:
            y = self._mix_shared_context(mix, x, context)
        else:
            y = mix(torch.cat([x, context.expand(len(x), -1, -1, -1)], dim=1))
        y = paint(act(y))
        alpha, colour = torch.sigmoid(y[:, :1]), torch.sigmoid(y[:, 1:])
        return alpha * colour + (1 - alpha) * context

    @staticmethod
    def _mix_shared_context(mix: nn.Module, x: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """The first output convolution over (features, context) with the context's share computed once.

        The same sum as convolving the concatenation, in another order, so it is used only in reduced
        precision, where rounding already differs; float32 keeps the concatenation's exact arithmetic.
        """
        assert isinstance(mix, nn.Conv2d)
        features = x.shape[1]
        shared = F.conv2d(context, mix.weight[:, features:], mix.bias, padding=mix.padding)
        return F.conv2d(x, mix.weight[:, :features], None, padding=mix.padding) + shared


def gaussian_kl(
    q_mu: torch.Tensor, q_logvar: torch.Tensor, p_mu: torch.Tensor, p_logvar: torch.Tensor
) -> torch.Tensor:
    """KL(q || p) of diagonal Gaussians, per element."""
    return 0.5 * (p_logvar - q_logvar + (q_logvar.exp() + (q_mu - p_mu) ** 2) / p_logvar.exp() - 1)


def to_tensor(images: np.ndarray | torch.Tensor, device: torch.device | str = "cpu") -> torch.Tensor:
    """uint8 (..., H, W, 3) -> float (..., 3, H, W) in [0, 1]."""
    t = torch.as_tensor(images, device=device)
    return t.movedim(-1, -3).float().div_(255.0)


def to_uint8(images: torch.Tensor) -> np.ndarray:
    """float (..., 3, H, W) in [0, 1] -> uint8 (..., H, W, 3)."""
    return (images.clamp(0, 1) * 255).round().to(torch.uint8).movedim(-3, -1).cpu().numpy()


def weighted_squares(error: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    """Per image, the sum of squared errors (B, C, H, W), each pixel's times its weight (B, 1, H, W)."""
    squares = error**2 if weights is None else error**2 * weights
    return squares.flatten(1).sum(1)


def foreground_weights(obs: torch.Tensor, context: torch.Tensor, weight: float) -> torch.Tensor | None:
    """`weight` where an image (B, 3, H, W) differs from its context image, 1 elsewhere; None for 1."""
    if weight == 1.0:
        return None
    differs = ((obs - context) ** 2).sum(1, keepdim=True) > FOREGROUND_DISTANCE
    return 1.0 + (weight - 1.0) * differs.float()


FOREGROUND_DISTANCE = 0.01
"""Squared RGB distance (colours in [0, 1]) from the context image above which a pixel is foreground."""
