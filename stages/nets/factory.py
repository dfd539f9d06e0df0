"""Networks built from their hyperparameters, by kind."""

from __future__ import annotations

from typing import Any

from torch import nn

from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.inverse import InverseModel
from stages.nets.keypoints import DEFAULT_KEYPOINT_CHANNELS

DECODERS = ("paint", "object")


def make_cvae(image_size: int, latent_dim: int, channels: tuple[int, ...], decoder: str) -> CVAE:
    if decoder == "object":
        from stages.nets.object_cvae import ObjectCVAE

        return ObjectCVAE(image_size, latent_dim, channels)
    if decoder != "paint":
        raise ValueError(f"unknown CVAE decoder {decoder!r}; choose one of {', '.join(DECODERS)}")
    return CVAE(image_size, latent_dim, channels)


def build(kind: str, hparams: dict[str, Any]) -> nn.Module:
    """Rebuild a network from the hyperparameters stored beside its weights."""
    channels = tuple(hparams["channels"])
    if kind == "cvae":
        return make_cvae(
            hparams["image_size"], hparams["latent_dim"], channels, hparams.get("decoder", "paint")
        )
    if kind in ("connectivity", "classifier"):
        return Connectivity(
            hparams["image_size"],
            hparams["z_dim"],
            channels,
            hparams.get("encoder", "conv"),
            hparams.get("keypoints", 32),
            tuple(hparams.get("keypoint_channels", DEFAULT_KEYPOINT_CHANNELS)),
        )
    if kind == "inverse":
        return InverseModel(
            hparams["image_size"],
            channels,
            hparams["action_dim"],
            hparams["action_bound"],
            hparams.get("bins", 0),
            hparams.get("encoder", "conv"),
            hparams.get("keypoints", 32),
            hparams.get("history", 0),
            tuple(hparams.get("keypoint_channels", DEFAULT_KEYPOINT_CHANNELS)),
        )
    if kind == "video":
        from stages.nets.video import VideoPredictor

        return VideoPredictor(
            hparams["image_size"],
            channels,
            hparams["action_dim"],
            hparams["action_bound"],
            hparams["latent_dim"],
        )
    raise ValueError(f"no network of kind {kind!r}")
