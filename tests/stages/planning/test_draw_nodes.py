import dataclasses

import pytest
import torch

from stages.core.config import HallucinateConfig
from stages.core.params import as_params
from stages.nets.cvae import CVAE
from stages.nets.factory import DECODERS, make_cvae
from stages.planning.hallucinate import draw_nodes


def refuse(*_: object) -> torch.Tensor:
    raise AssertionError("the other judgement was used")


@pytest.mark.parametrize(
    ("reencode", "unused"), [("latents", "reencoding_error"), ("pixels", "latent_reencoding_error")]
)
def test_oversampling_keeps_the_samples_its_judgement_scores_best(
    reencode: str, unused: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    torch.manual_seed(0)
    cvae = CVAE(32, 4, (8, 16, 32)).eval()
    context = torch.rand(1, 3, 32, 32)
    config = HallucinateConfig(n_samples=20, oversample=2.0, precision="fp32", reencode=reencode)
    drawn, latents = cvae.sample_with_latents(context, 40, torch.Generator().manual_seed(7))
    if reencode == "latents":
        errors = cvae.latent_reencoding_error(drawn, latents, context)
    else:
        errors = cvae.reencoding_error(drawn, context)
    monkeypatch.setattr(CVAE, unused, refuse)
    kept = draw_nodes(cvae, context, config, seed=7)
    best = torch.argsort(errors)[:20].sort().values
    assert torch.equal(kept, drawn[best])


def test_the_pixel_judgement_stays_out_of_the_cache_key() -> None:
    config = HallucinateConfig()
    assert "reencode" not in as_params(config)
    assert as_params(dataclasses.replace(config, reencode="latents"))["reencode"] == "latents"


@pytest.mark.parametrize("decoder", DECODERS)
def test_every_decoder_draws_its_nodes_from_its_own_prior(decoder: str) -> None:
    torch.manual_seed(0)
    cvae = make_cvae(32, 4, (8, 16, 32), decoder).eval()
    context = torch.rand(1, 3, 32, 32)
    config = HallucinateConfig(n_samples=12, oversample=1.0, precision="fp32")
    images, latents = cvae.sample_with_latents(context, 12, torch.Generator().manual_seed(3))
    assert torch.equal(draw_nodes(cvae, context, config, seed=3), images)
    assert torch.equal(cvae.sample(context, 12, torch.Generator().manual_seed(3)), images)
    torch.testing.assert_close(cvae.decode_latents(latents, context), images)
