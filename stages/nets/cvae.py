"""The conditional VAE p(o | c) that hallucinates images of a context."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
from torch import nn

from stages.nets.layers import LOGVAR_RANGE, ContextDecoder, ConvEncoder, gaussian_kl, weighted_squares


def in_chunks(decode: Callable[[int, int], torch.Tensor], n: int, chunk: int) -> torch.Tensor:
    """decode(start, stop) over consecutive slices of at most `chunk` of n items, concatenated."""
    return torch.cat([decode(i, min(i + chunk, n)) for i in range(0, n, chunk)])


class CVAE(nn.Module):
    """p(o | c) = sum_z p(o | z, c) p(z | c), with a learned prior on the context and q(z | o, c)."""

    decode_chunk = 64
    """Images decoded (or encoded) per pass when sampling many: a batch of this size keeps a layer's
    activations in the CPU's caches and gives the same images. On a 2-core CPU in float32, 256 at a time
    take 1.9 times as long, 1,500 at once longer still; in bfloat16, 64 and 256 take about as long."""

    def __init__(
        self,
        image_size: int,
        latent_dim: int,
        channels: tuple[int, ...],
        decoder_width: int = 0,
        mix_kernel: int = 3,
    ) -> None:
        super().__init__()
        self.hparams: dict[str, Any] = {
            "image_size": image_size,
            "latent_dim": latent_dim,
            "channels": list(channels),
            **({"decoder_width": decoder_width} if decoder_width else {}),
            **({"mix_kernel": mix_kernel} if mix_kernel != 3 else {}),
        }
        context_dim = 64
        self.context_encoder = ConvEncoder(3, image_size, channels, context_dim)
        self.posterior = ConvEncoder(6, image_size, channels, 2 * latent_dim)
        self.prior = nn.Sequential(nn.LeakyReLU(0.2), nn.Linear(context_dim, 2 * latent_dim))
        self.decoder = ContextDecoder(
            latent_dim, context_dim, image_size, channels, decoder_width, mix_kernel
        )
        self.latent_dim = latent_dim

    def losses(
        self, obs: torch.Tensor, context: torch.Tensor, sigma: float, weights: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-image Gaussian NLL (up to a constant; each pixel's term times its `weights` (B, 1, H, W) when
        given) and KL(q || prior) per image and latent dimension, in float32 also under autocast."""
        h = self.context_encoder(context)
        q_mu, q_logvar = self.posterior(torch.cat([obs, context], dim=1)).float().chunk(2, dim=1)
        p_mu, p_logvar = self.prior(h).float().chunk(2, dim=1)
        q_logvar, p_logvar = q_logvar.clamp(*LOGVAR_RANGE), p_logvar.clamp(*LOGVAR_RANGE)
        z = q_mu + torch.randn_like(q_mu) * (0.5 * q_logvar).exp()
        recon = self.decoder(z, h, context).float()
        nll = weighted_squares(recon - obs, weights) / (2 * sigma**2)
        return nll, gaussian_kl(q_mu, q_logvar, p_mu, p_logvar)

    @torch.no_grad()
    def sample(self, context: torch.Tensor, n: int, generator: torch.Generator | None = None) -> torch.Tensor:
        """n images from p(o | c) for one context image (1, 3, H, W)."""
        return self.sample_with_latents(context, n, generator)[0]

    @torch.no_grad()
    def sample_with_latents(
        self, context: torch.Tensor, n: int, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """n images from p(o | c) for one context image (1, 3, H, W), and the prior latents (n, latent_dim)
        they were decoded from."""
        h = self.context_encoder(context)
        p_mu, p_logvar = self.prior(h).chunk(2, dim=1)
        p_logvar = p_logvar.clamp(*LOGVAR_RANGE)
        noise = torch.randn(n, self.latent_dim, generator=generator, device=context.device)
        z = p_mu + noise * (0.5 * p_logvar).exp()

        def decode(i: int, j: int) -> torch.Tensor:
            return self.decoder(z[i:j], h.expand(j - i, -1), context)

        return in_chunks(decode, n, self.decode_chunk), z

    @torch.no_grad()
    def reconstruct(self, images: torch.Tensor, contexts: torch.Tensor) -> torch.Tensor:
        """decode(mean of q(z | x, c)) for images (B, 3, H, W), each with its own context image."""
        return self._decode_posterior_mean(images, contexts, self.context_encoder(contexts))

    @torch.no_grad()
    def reencoding_error(self, images: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """Squared error of decode(mean of q(z | x, c)) against x, per image of one context (1, 3, H, W).

        Images the model can explain are reproduced almost exactly; malformed samples are not.
        """
        h = self.context_encoder(context)

        def error(i: int, j: int) -> torch.Tensor:
            recon = self._decode_posterior_mean(images[i:j], context, h.expand(j - i, -1)).float()
            return ((recon - images[i:j]) ** 2).flatten(1).sum(1)

        return in_chunks(error, len(images), self.decode_chunk)

    @torch.no_grad()
    def latent_reencoding_error(
        self, images: torch.Tensor, latents: torch.Tensor, context: torch.Tensor
    ) -> torch.Tensor:
        """Squared distance, in units of the prior's standard deviation, between the latent each image was
        decoded from and the mean of q(z | image, c), per image of one context (1, 3, H, W). It needs the
        encoder alone, where `reencoding_error` also decodes every image again."""
        std = self.prior_std(context).float()
        encoded = in_chunks(
            lambda i, j: self.latents_of(images[i:j], context).float(), len(images), self.decode_chunk
        )
        return (((encoded - latents.float()) / std) ** 2).sum(1)

    def _decode_posterior_mean(
        self, images: torch.Tensor, contexts: torch.Tensor, h: torch.Tensor
    ) -> torch.Tensor:
        """`contexts`: one per image (B, 3, H, W), or one shared by all of them (1, 3, H, W)."""
        per_image = contexts.expand(len(images), -1, -1, -1)
        q_mu, _ = self.posterior(torch.cat([images, per_image], dim=1)).chunk(2, dim=1)
        return self.decoder(q_mu, h, contexts)

    @torch.no_grad()
    def latents_of(self, images: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """The mean of q(z | o, c) of each image (B, 3, H, W) of one context (1, 3, H, W)."""
        pair = torch.cat([images, context.expand(len(images), -1, -1, -1)], dim=1)
        return self.posterior(pair).chunk(2, dim=1)[0]

    @torch.no_grad()
    def decode_latents(self, z: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """The images of latents (B, latent_dim) in one context (1, 3, H, W)."""
        return self.decoder(z, self.context_encoder(context).expand(len(z), -1), context)

    @torch.no_grad()
    def prior_std(self, context: torch.Tensor) -> torch.Tensor:
        """The standard deviation of p(z | c) per latent dimension, for one context (1, 3, H, W)."""
        _, logvar = self.prior(self.context_encoder(context)).chunk(2, dim=1)
        return (0.5 * logvar.clamp(*LOGVAR_RANGE)).exp()[0]

    @torch.no_grad()
    def sample_batch(self, contexts: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """One image from p(o | c) per context image (B, 3, H, W)."""
        h = self.context_encoder(contexts)
        p_mu, p_logvar = self.prior(h).chunk(2, dim=1)
        p_logvar = p_logvar.clamp(*LOGVAR_RANGE)
        noise = torch.randn(p_mu.shape, generator=generator, device=contexts.device)
        return self.decoder(p_mu + noise * (0.5 * p_logvar).exp(), h, contexts)
