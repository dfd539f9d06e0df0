"""Networks built from their hyperparameters, by kind."""

from __future__ import annotations

from typing import Any

from torch import nn

from stages.core.config import CvaeConfig, EncoderConfig, InverseConfig
from stages.core.params import from_params
from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.inverse import InverseModel

DECODERS = ("paint", "object")


def make_cvae(
    image_size: int,
    latent_dim: int,
    channels: tuple[int, ...],
    decoder: str,
    decoder_width: int = 0,
    mix_kernel: int = 3,
) -> CVAE:
    if decoder == "object":
        from stages.nets.object_cvae import ObjectCVAE

        return ObjectCVAE(image_size, latent_dim, channels)
    if decoder != "paint":
        raise ValueError(f"unknown CVAE decoder {decoder!r}; choose one of {', '.join(DECODERS)}")
    return CVAE(image_size, latent_dim, channels, decoder_width, mix_kernel)


def build(kind: str, hparams: dict[str, Any]) -> nn.Module:
    """Rebuild a network from the hyperparameters stored beside its weights. A network stores only the
    settings that differ from what the stages did before the setting existed; the missing ones take the
    config's defaults, which say them once."""
    channels = tuple(hparams["channels"])
    if kind == "cvae":
        cvae = from_params(CvaeConfig, hparams)
        return make_cvae(
            cvae.image_size,
            hparams["latent_dim"],
            channels,
            cvae.decoder,
            cvae.decoder_width,
            cvae.mix_kernel,
        )
    encoder = from_params(EncoderConfig, hparams)
    if kind in ("connectivity", "classifier"):
        return Connectivity(
            encoder.image_size,
            hparams["z_dim"],
            channels,
            encoder.encoder,
            encoder.keypoints,
            encoder.keypoint_channels,
        )
    if kind == "inverse":
        named = {**hparams, **({"action_bins": hparams["bins"]} if "bins" in hparams else {})}
        inverse = from_params(InverseConfig, named)
        return InverseModel(
            encoder.image_size,
            channels,
            hparams["action_dim"],
            hparams["action_bound"],
            inverse.action_bins,
            encoder.encoder,
            encoder.keypoints,
            inverse.history,
            encoder.keypoint_channels,
            int(hparams.get("kind_classes", 0)),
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
