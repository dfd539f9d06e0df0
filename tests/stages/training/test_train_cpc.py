import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from stages.core.config import CpcConfig
from stages.data.datasets import Frames, load_frames
from stages.nets.connectivity import Connectivity
from stages.settings.presets import preset_config
from stages.training.cpc_banks import Banks
from stages.training.cpc_checks import domain_alteration
from stages.training.cpc_eval import bank_plausibility, set_plausibility_floor
from stages.training.cpc_losses import contrastive_logits, plausibility_loss


def block_free_banks(frames: Frames) -> Banks:
    """Real frames as the 'reconstructions' (five trajectories per context, a sixth held out) and bare
    context images, with no block, as the malformed 'prior samples'."""
    shape = frames.observations.shape
    real = frames.observations[:, :5].reshape(shape[0], -1, *shape[-3:])
    fake = frames.contexts[:, None].expand(-1, 8, -1, -1, -1).contiguous()
    return Banks(samples=fake, reconstructions=real, held_out=frames.observations[:, 5])


def trained_head(frames: Frames, banks: Banks, steps: int) -> tuple[Connectivity, list[float]]:
    config = preset_config(CpcConfig, "tiny")
    torch.manual_seed(0)
    model = Connectivity(config.image_size, config.z_dim, config.channels)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    rng = np.random.default_rng(0)
    contexts = np.arange(frames.n_contexts)
    losses = []
    for _ in range(steps):
        optimizer.zero_grad()
        loss = plausibility_loss(model, frames, banks, 8, contexts, rng)
        loss.backward()
        optimizer.step()
        losses.append(float(loss.detach()))
    return model, losses


def test_plausibility_head_tells_frames_from_malformed_samples(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 32)
    banks = block_free_banks(frames)
    model, losses = trained_head(frames, banks, steps=300)
    assert np.mean(losses[-10:]) < 0.1 * np.mean(losses[:10])
    held_out = bank_plausibility(model, frames, banks.held_out)
    samples = bank_plausibility(model, frames, banks.samples)
    assert float(held_out.median()) > float(samples.max())


def test_floor_is_the_quantile_of_held_out_reconstructions(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 32)
    banks = block_free_banks(frames)
    model, _ = trained_head(frames, banks, steps=5)
    summary = set_plausibility_floor(model, frames, banks, quantile=0.25)
    held_out = bank_plausibility(model, frames, banks.held_out).double()
    samples = bank_plausibility(model, frames, banks.samples)
    floor = float(torch.quantile(held_out, 0.25))
    assert np.isclose(float(model.plausibility_floor), floor, atol=1e-4)
    assert summary["plausible_samples"] == round(float((samples >= floor).double().mean()), 4)


def test_altered_negatives_add_a_column_per_anchor(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 32)
    plain = preset_config(CpcConfig, "tiny", hallucinated_negatives=0)
    extra = preset_config(CpcConfig, "tiny", hallucinated_negatives=0, altered_negatives=2)
    model = Connectivity(plain.image_size, plain.z_dim, plain.channels).eval()
    flipped = lambda images, rng: images[:, ::-1]  # noqa: E731
    c, cpu = np.arange(2), torch.device("cpu")
    without = contrastive_logits(model, frames, None, plain, np.random.default_rng(0), cpu, c)
    with_altered = contrastive_logits(model, frames, None, extra, np.random.default_rng(0), cpu, c, flipped)
    P, M = plain.anchors_per_context, plain.negatives
    assert without.shape == (2, P, P + M) and with_altered.shape == (2, P, P + M + 2 * P)
    assert torch.allclose(without, with_altered[..., : P + M])


def test_only_a_domain_with_altered_frames_takes_altered_negatives() -> None:
    asked = preset_config(CpcConfig, "tiny", altered_negatives=1)
    assert domain_alteration("insertion", asked) is not None
    assert domain_alteration("arm", asked) is not None
    assert domain_alteration("wall", preset_config(CpcConfig, "tiny")) is None
    with pytest.raises(HtmError, match="--altered-negatives"):
        domain_alteration("wall", asked)
