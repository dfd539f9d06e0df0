"""The contrastive energy model log f(o, o') = z'^T W z, with its plausibility head."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from stages.nets.cvae import CVAE
from stages.nets.keypoints import DEFAULT_KEYPOINT_CHANNELS, ENCODERS, KeypointEncoder, KeypointsBesideConv
from stages.nets.layers import ConvEncoder


class Connectivity(nn.Module):
    """The CPC energy model: z = g(o, c) and log f(o -> o') = z'^T W z."""

    def __init__(
        self,
        image_size: int,
        z_dim: int,
        channels: tuple[int, ...],
        encoder: str = "conv",
        keypoints: int = 32,
        keypoint_channels: tuple[int, ...] = DEFAULT_KEYPOINT_CHANNELS,
    ) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {"image_size": image_size, "z_dim": z_dim, "channels": list(channels)}
        self.encoder: nn.Module
        if encoder == "keypoints":
            self.hparams |= {"encoder": encoder, "keypoints": keypoints}
            self.encoder = KeypointEncoder(6, channels, keypoints, z_dim)
        elif encoder == "both":
            self.hparams |= {
                "encoder": encoder,
                "keypoints": keypoints,
                "keypoint_channels": list(keypoint_channels),
            }
            self.encoder = KeypointsBesideConv(6, image_size, channels, keypoint_channels, keypoints, z_dim)
        elif encoder == "conv":
            self.encoder = ConvEncoder(6, image_size, channels, z_dim)
        else:
            raise ValueError(f"unknown encoder {encoder!r}; choose one of {', '.join(ENCODERS)}")
        self.W = nn.Parameter(torch.eye(z_dim) + 0.01 * torch.randn(z_dim, z_dim))
        self.plausibility_head = nn.Sequential(nn.Linear(z_dim, 64), nn.LeakyReLU(0.2), nn.Linear(64, 1))
        self.plausibility_floor: torch.Tensor
        self.register_buffer("plausibility_floor", torch.tensor(float("-inf")))

    def embed(self, obs: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        return self.encoder(torch.cat([obs, context], dim=1))

    def log_scores(self, z_from: torch.Tensor, z_to: torch.Tensor) -> torch.Tensor:
        """Matrix of log f(i -> j) = z_j^T W z_i for all pairs, (len(z_from), len(z_to))."""
        return (z_from @ self.W.T) @ z_to.T

    def plausibility(self, z: torch.Tensor) -> torch.Tensor:
        """Log-odds that an embedded image is a state the data holds rather than a malformed sample."""
        return self.plausibility_head(z).squeeze(-1)

    def init_encoder_from(self, cvae: CVAE) -> None:
        """Copy the CVAE posterior's convolutions (the same (o, c) input and widths) into the encoder; a
        keypoint encoder, whose trunk has another shape, keeps its own start (`both` starts its convolutions
        from the CVAE and its keypoints from random weights)."""
        if not isinstance(self.encoder, ConvEncoder | KeypointsBesideConv):
            return
        self.encoder.trunk.load_state_dict(cvae.posterior.trunk.state_dict())
