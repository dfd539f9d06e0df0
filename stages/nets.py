"""The three networks of HTM: the conditional VAE, the CPC connectivity model and the inverse model."""

from __future__ import annotations

from typing import Any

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

    def __init__(self, latent_dim: int, context_dim: int, image_size: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        widths = tuple(reversed(channels))
        self.side = image_size // 2 ** len(channels)
        self.widths = widths
        self.fc = nn.Linear(latent_dim + context_dim, widths[0] * self.side * self.side)
        ups: list[nn.Module] = []
        for w_in, w_out in zip(widths, (*widths[1:], widths[-1]), strict=True):
            ups += [nn.ConvTranspose2d(w_in, w_out, 4, stride=2, padding=1), nn.LeakyReLU(0.2)]
        self.up = nn.Sequential(*ups)
        paint = nn.Conv2d(widths[-1], 4, 3, padding=1)
        nn.init.constant_(paint.bias[:1], -3.0)  # type: ignore[index]
        self.out = nn.Sequential(
            nn.Conv2d(widths[-1] + 3, widths[-1], 3, padding=1), nn.LeakyReLU(0.2), paint
        )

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


class CVAE(nn.Module):
    """p(o | c) = sum_z p(o | z, c) p(z | c), with a learned prior on the context and q(z | o, c)."""

    def __init__(self, image_size: int, latent_dim: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {
            "image_size": image_size,
            "latent_dim": latent_dim,
            "channels": list(channels),
        }
        context_dim = 64
        self.context_encoder = ConvEncoder(3, image_size, channels, context_dim)
        self.posterior = ConvEncoder(6, image_size, channels, 2 * latent_dim)
        self.prior = nn.Sequential(nn.LeakyReLU(0.2), nn.Linear(context_dim, 2 * latent_dim))
        self.decoder = ContextDecoder(latent_dim, context_dim, image_size, channels)
        self.latent_dim = latent_dim

    def losses(
        self, obs: torch.Tensor, context: torch.Tensor, sigma: float
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-image Gaussian NLL (up to a constant) and KL(q || prior) per image and latent dimension,
        in float32 also when the networks run under autocast."""
        h = self.context_encoder(context)
        q_mu, q_logvar = self.posterior(torch.cat([obs, context], dim=1)).float().chunk(2, dim=1)
        p_mu, p_logvar = self.prior(h).float().chunk(2, dim=1)
        q_logvar, p_logvar = q_logvar.clamp(*LOGVAR_RANGE), p_logvar.clamp(*LOGVAR_RANGE)
        z = q_mu + torch.randn_like(q_mu) * (0.5 * q_logvar).exp()
        recon = self.decoder(z, h, context).float()
        nll = ((recon - obs) ** 2).flatten(1).sum(1) / (2 * sigma**2)
        return nll, gaussian_kl(q_mu, q_logvar, p_mu, p_logvar)

    @torch.no_grad()
    def sample(self, context: torch.Tensor, n: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """n images from p(o | c) for one context image (1, 3, H, W)."""
        h = self.context_encoder(context)
        p_mu, p_logvar = self.prior(h).chunk(2, dim=1)
        p_logvar = p_logvar.clamp(*LOGVAR_RANGE)
        noise = torch.randn(n, self.latent_dim, generator=generator, device=context.device)
        z = p_mu + noise * (0.5 * p_logvar).exp()
        return self.decoder(z, h.expand(n, -1), context)

    @torch.no_grad()
    def reconstruct(self, images: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
        """decode(mean of q(z | x, c)) for images (B, 3, H, W), each with its own context image."""
        return self._decode_posterior_mean(images, contexts, self.context_encoder(contexts))

    @torch.no_grad()
    def reencoding_error(self, images: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """Squared error of decode(mean of q(z | x, c)) against x, per image of one context (1, 3, H, W).

        Images the model can explain are reproduced almost exactly; malformed samples are not.
        """
        n = len(images)
        h = self.context_encoder(context).expand(n, -1)
        recon = self._decode_posterior_mean(images, context, h).float()
        return ((recon - images) ** 2).flatten(1).sum(1)

    def _decode_posterior_mean(
        self, images: torch.Tensor, contexts: torch.Tensor, h: torch.Tensor
    ) -> torch.Tensor:
        """`contexts`: one per image (B, 3, H, W), or one shared by all of them (1, 3, H, W)."""
        per_image = contexts.expand(len(images), -1, -1, -1)
        q_mu, _ = self.posterior(torch.cat([images, per_image], dim=1)).chunk(2, dim=1)
        return self.decoder(q_mu, h, contexts)

    @torch.no_grad()
    def sample_batch(self, contexts: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """One image from p(o | c) per context image (B, 3, H, W)."""
        h = self.context_encoder(contexts)
        p_mu, p_logvar = self.prior(h).chunk(2, dim=1)
        p_logvar = p_logvar.clamp(*LOGVAR_RANGE)
        noise = torch.randn(p_mu.shape, generator=generator, device=contexts.device)
        return self.decoder(p_mu + noise * (0.5 * p_logvar).exp(), h, contexts)


class Connectivity(nn.Module):
    """The CPC energy model: z = g(o, c) and log f(o -> o') = z'^T W z."""

    def __init__(self, image_size: int, z_dim: int, channels: tuple[int, ...]) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {"image_size": image_size, "z_dim": z_dim, "channels": list(channels)}
        self.encoder = ConvEncoder(6, image_size, channels, z_dim)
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
        """Copy the CVAE posterior's convolutions (the same (o, c) input and widths) into the encoder."""
        self.encoder.trunk.load_state_dict(cvae.posterior.trunk.state_dict())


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


DECODERS = ("paint", "object")


def make_cvae(image_size: int, latent_dim: int, channels: tuple[int, ...], decoder: str) -> CVAE:
    if decoder == "object":
        from stages.object_cvae import ObjectCVAE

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
        return Connectivity(hparams["image_size"], hparams["z_dim"], channels)
    if kind == "inverse":
        return InverseModel(
            hparams["image_size"],
            channels,
            hparams["action_dim"],
            hparams["action_bound"],
            hparams.get("bins", 0),
        )
    if kind == "video":
        from stages.video_net import VideoPredictor

        return VideoPredictor(
            hparams["image_size"],
            channels,
            hparams["action_dim"],
            hparams["action_bound"],
            hparams["latent_dim"],
        )
    raise ValueError(f"no network of kind {kind!r}")


def to_tensor(images: np.ndarray | torch.Tensor, device: torch.device | str = "cpu") -> torch.Tensor:
    """uint8 (..., H, W, 3) -> float (..., 3, H, W) in [0, 1]."""
    t = torch.as_tensor(images, device=device)
    return t.movedim(-1, -3).float().div_(255.0)


def to_uint8(images: torch.Tensor) -> np.ndarray:
    """float (..., 3, H, W) in [0, 1] -> uint8 (..., H, W, 3)."""
    return (images.clamp(0, 1) * 255).round().to(torch.uint8).movedim(-3, -1).cpu().numpy()


__all__ = ["CVAE", "Connectivity", "InverseModel", "build", "to_tensor", "to_uint8"]
