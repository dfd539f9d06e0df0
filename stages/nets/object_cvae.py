"""A conditional VAE for domains whose scene stays while the agent itself changes between contexts.

The agent of an image is what differs from the scene's background (the per-pixel median of the training
contexts). The latent code holds where the agent is and how far it is turned from the context's agent:
z = (x, y, turn / pi, rest) with x, y in [-1, 1] image coordinates. The decoder moves and turns the
context's own agent pixels there, over the context with its agent erased, so that every hallucination
shows the context's shape, however unlike the training shapes it is.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from stages.nets.cvae import CVAE, in_chunks
from stages.nets.layers import LOGVAR_RANGE, ConvEncoder, gaussian_kl, weighted_squares

AGENT_DISTANCE = 0.1
"""Squared RGB distance (colours in [0, 1]) from the background at which a pixel is half agent."""
AGENT_SHARPNESS = 100.0
"""Steepness of the agent mask around that distance."""
POSE_LOGVAR = 2 * math.log(0.02)
"""Log-variance of q(z | o, c) in the three pose dimensions: the pose is seen in o, so the posterior is
narrow there (2% of the image), and the prior alone learns how poses spread in a context."""
PRIOR_LOGVAR = 2 * math.log(0.5)
"""Initial log-variance of the prior: half the image either way."""
BACKGROUND_FRAMES = 512
"""Training context images whose per-pixel median is the background."""


def soft_clamp(logvar: torch.Tensor) -> torch.Tensor:
    """Log-variances squashed smoothly into LOGVAR_RANGE. A hard clamp stops the gradient at its ends, and
    the prior's variance over positions, once past the upper end, then drifts without bound."""
    low, high = LOGVAR_RANGE
    middle, half = (low + high) / 2, (high - low) / 2
    return middle + half * torch.tanh((logvar - middle) / half)


def pixel_grid(size: int) -> torch.Tensor:
    """(size, size, 2) (x, y) coordinates in [-1, 1], as `grid_sample` reads them."""
    ys, xs = torch.meshgrid(torch.linspace(-1, 1, size), torch.linspace(-1, 1, size), indexing="ij")
    return torch.stack([xs, ys], -1)


def turn_matrices(angle: torch.Tensor) -> torch.Tensor:
    """(B, 2, 2) rotations by -angle: they map a point of the output back onto the context."""
    cos, sin = torch.cos(angle), torch.sin(angle)
    return torch.stack([torch.stack([cos, sin], -1), torch.stack([-sin, cos], -1)], -2)


class ObjectCVAE(CVAE):
    """p(o | c) whose samples are the context's agent moved and turned (see the module docstring)."""

    decode_chunk = 256
    """Its renderer moves pixels instead of running convolutions, and fewer, larger passes are faster:
    1,500 samples judged by their pixels took 0.389 s in passes of 256 against 0.415 s in passes of 64
    (float32, 2-core CPU)."""

    def __init__(self, image_size: int, latent_dim: int, channels: tuple[int, ...]) -> None:
        if latent_dim < 3:
            raise ValueError(
                f"the object decoder needs a latent of at least 3 (x, y, turn), got {latent_dim}"
            )
        super().__init__(image_size, latent_dim, channels)
        self.hparams["decoder"] = "object"
        self.turn = ConvEncoder(6, image_size, channels, 2)
        self.pose_prior = nn.Parameter(
            torch.stack([torch.zeros(latent_dim), torch.full((latent_dim,), PRIOR_LOGVAR)])
        )
        """Mean and log-variance of p(z): where agents stand and how they turn is the same in every context
        (the scene stays), and a prior computed from the context drifted off the table on some seeds."""
        self.background: torch.Tensor
        self.grid: torch.Tensor
        self.register_buffer("background", torch.full((3, image_size, image_size), 0.5))
        self.register_buffer("grid", pixel_grid(image_size))

    def set_background(self, contexts: torch.Tensor) -> None:
        """The per-pixel median of context images (B, 3, H, W): the scene without its agents."""
        self.background.copy_(contexts.float().median(dim=0).values)

    def agent_mask(self, images: torch.Tensor) -> torch.Tensor:
        distance = ((images.float() - self.background[None]) ** 2).sum(1, keepdim=True)
        return torch.sigmoid(AGENT_SHARPNESS * (distance - AGENT_DISTANCE))

    def centre(self, mask: torch.Tensor) -> torch.Tensor:
        """(B, 2) mask-weighted mean position."""
        weights = mask[:, 0]
        total = weights.sum((1, 2)).clamp(min=1e-3)[:, None]
        return torch.einsum("bhw,hwc->bc", weights, self.grid) / total

    def posterior_params(self, obs: torch.Tensor, context: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-variance of q(z | o, c): the agent's position in o, its turn from the context's
        agent (from a learned (cos, sin) head), and the rest from the posterior encoder."""
        pair = torch.cat([obs, context], dim=1)
        mu, logvar = self.posterior(pair).float().chunk(2, dim=1)
        cos_sin = self.turn(pair).float()
        turn = torch.atan2(cos_sin[:, 1], cos_sin[:, 0]) / math.pi
        position = self.centre(self.agent_mask(obs))
        pose_logvar = torch.full_like(logvar[:, :3], POSE_LOGVAR)
        return torch.cat([position, turn[:, None], mu[:, 3:]], 1), torch.cat([pose_logvar, logvar[:, 3:]], 1)

    def render(self, z: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """The context (one per sample, or one shared) with its agent moved to z's position and turned."""
        z = z.float()
        context = context.float().expand(len(z), -1, -1, -1)
        mask = self.agent_mask(context)
        source = (
            torch.einsum("bij,bhwj->bhwi", turn_matrices(z[:, 2] * math.pi), self.grid - z[:, None, None, :2])
            + self.centre(mask)[:, None, None]
        )
        agent = F.grid_sample(context * mask, source, align_corners=True)
        agent_mask = F.grid_sample(mask, source, align_corners=True)
        erased = F.max_pool2d(mask, 3, stride=1, padding=1)
        scene = (1 - erased) * context + erased * self.background[None]
        return agent + (1 - agent_mask) * scene

    def losses(
        self, obs: torch.Tensor, context: torch.Tensor, sigma: float, weights: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        q_mu, q_logvar = self.posterior_params(obs, context)
        p_mu, p_logvar = self.pose_prior[:1], self.pose_prior[1:]
        q_logvar, p_logvar = soft_clamp(q_logvar), soft_clamp(p_logvar)
        z = q_mu + torch.randn_like(q_mu) * (0.5 * q_logvar).exp()
        nll = weighted_squares(self.render(z, context) - obs.float(), weights) / (2 * sigma**2)
        return nll, gaussian_kl(q_mu, q_logvar, p_mu, p_logvar)

    def _prior_sample(self, noise: torch.Tensor) -> torch.Tensor:
        return self.pose_prior[0] + noise * (0.5 * soft_clamp(self.pose_prior[1])).exp()

    def _render_prior(
        self, n: int, context: torch.Tensor, generator: torch.Generator | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """n poses from the prior, each rendered in the shared context or in its own, and the poses."""
        noise = torch.randn(n, self.latent_dim, generator=generator, device=context.device)
        z = self._prior_sample(noise)
        shared = len(context) == 1

        def render(i: int, j: int) -> torch.Tensor:
            return self.render(z[i:j], context if shared else context[i:j])

        return in_chunks(render, n, self.decode_chunk), z

    @torch.no_grad()
    def sample_with_latents(
        self, context: torch.Tensor, n: int, generator: torch.Generator | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        return self._render_prior(n, context, generator)

    @torch.no_grad()
    def sample_batch(self, contexts: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        return self._render_prior(len(contexts), contexts, generator)[0]

    @torch.no_grad()
    def latents_of(self, images: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        return self.posterior_params(images, context.expand(len(images), -1, -1, -1))[0]

    @torch.no_grad()
    def decode_latents(self, z: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        return self.render(z, context)

    @torch.no_grad()
    def prior_std(self, context: torch.Tensor) -> torch.Tensor:
        return (0.5 * soft_clamp(self.pose_prior[1])).exp()

    def _decode_posterior_mean(
        self, images: torch.Tensor, contexts: torch.Tensor, h: torch.Tensor
    ) -> torch.Tensor:
        q_mu, _ = self.posterior_params(images, contexts.expand(len(images), -1, -1, -1))
        return self.render(q_mu, contexts)
