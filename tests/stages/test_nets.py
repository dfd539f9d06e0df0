import torch

from stages.nets import CVAE
from stages.precision import autocast, prepare


def decode(cvae: CVAE, z: torch.Tensor, context: torch.Tensor, shared: bool) -> torch.Tensor:
    h = cvae.context_encoder(context).expand(len(z), -1)
    contexts = context if shared else context.expand(len(z), -1, -1, -1).contiguous()
    return cvae.decoder(z, h, contexts)


def test_a_shared_context_decodes_exactly_as_one_context_per_sample_in_float32() -> None:
    torch.manual_seed(0)
    cvae = CVAE(32, 4, (8, 16, 32)).eval()
    z, context = torch.randn(12, 4), torch.rand(1, 3, 32, 32)
    with torch.no_grad():
        assert torch.equal(decode(cvae, z, context, True), decode(cvae, z, context, False))


def test_a_shared_context_in_bfloat16_stays_close_to_one_context_per_sample() -> None:
    torch.manual_seed(0)
    cvae = prepare(CVAE(32, 4, (8, 16, 32)).eval(), "bf16")
    z, context = torch.randn(12, 4), torch.rand(1, 3, 32, 32)
    with torch.no_grad(), autocast("bf16", torch.device("cpu")):
        shared = decode(cvae, z, context, True).float()
        per_sample = decode(cvae, z, context, False).float()
    assert shared.shape == per_sample.shape == (12, 3, 32, 32)
    assert (shared - per_sample).abs().max() < 0.02
