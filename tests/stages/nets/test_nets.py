import torch

from stages.core.config import CvaeConfig, InverseConfig
from stages.core.params import as_params
from stages.core.precision import autocast, prepare
from stages.nets.cvae import CVAE
from stages.nets.factory import build
from stages.nets.inverse import InverseModel
from stages.nets.layers import LOGVAR_RANGE, foreground_weights, weighted_squares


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


def test_a_binned_inverse_model_acts_on_its_most_likely_value_of_each_component() -> None:
    torch.manual_seed(0)
    model = InverseModel(8, (4,), 2, 0.05, bins=5).eval()
    images = torch.rand(3, 3, 8, 8)
    with torch.no_grad():
        logits = model.logits(images, images, images)
        actions = model(images, images, images)
    assert logits.shape == (3, 2, 5)
    assert torch.equal(actions, torch.linspace(-0.05, 0.05, 5)[logits.argmax(-1)])
    labels = torch.tensor([[-0.05, -0.031], [0.0, 0.02], [0.05, 0.07]])
    assert model.bin_of(labels).tolist() == [[0, 1], [2, 3], [4, 4]]


def test_a_binned_inverse_model_is_rebuilt_from_its_hyperparameters_and_an_unbinned_one_as_before() -> None:
    binned = build("inverse", InverseModel(8, (4,), 4, 0.05, bins=7).hparams)
    assert isinstance(binned, InverseModel) and binned.bins == 7
    plain = InverseModel(8, (4,), 4, 0.05)
    assert "bins" not in plain.hparams and "values" not in plain.state_dict()
    rebuilt = build("inverse", plain.hparams)
    rebuilt.load_state_dict(plain.state_dict())
    images = torch.rand(2, 3, 8, 8)
    with torch.no_grad():
        assert torch.equal(rebuilt(images, images, images), plain(images, images, images))


def test_foreground_weights_weigh_the_pixels_that_differ_from_the_context() -> None:
    context = torch.zeros(2, 3, 4, 4)
    obs = context.clone()
    obs[0, 1, 2, 3] = 1.0
    assert foreground_weights(obs, context, 1.0) is None
    weights = foreground_weights(obs, context, 20.0)
    assert weights is not None and weights.shape == (2, 1, 4, 4)
    assert weights[0, 0, 2, 3] == 20.0 and float(weights.sum()) == 20.0 + 31.0
    error = torch.ones(2, 3, 4, 4)
    assert torch.equal(weighted_squares(error, weights), torch.tensor([3.0 * 35, 3.0 * 16]))


def test_a_foreground_weight_of_one_stays_out_of_the_cache_key() -> None:
    assert "foreground_weight" not in as_params(CvaeConfig())
    assert as_params(CvaeConfig(foreground_weight=20.0))["foreground_weight"] == 20.0


def test_an_inverse_model_with_history_reads_the_previous_observation_and_is_rebuilt_with_it() -> None:
    torch.manual_seed(0)
    model = InverseModel(16, (8, 16), 2, 1.0, history=1).eval()
    obs, target, context, before = (torch.rand(3, 3, 16, 16) for _ in range(4))
    with torch.no_grad():
        moving, resting = model(obs, target, context, before), model(obs, target, context)
        assert not torch.allclose(moving, resting), "the previous observation changes the action"
        rebuilt = build("inverse", model.hparams)
        rebuilt.load_state_dict(model.state_dict())
        assert torch.equal(rebuilt(obs, target, context, before), moving)
    assert "history" not in InverseModel(16, (8, 16), 2, 1.0).hparams
    assert "history" not in as_params(InverseConfig()) and as_params(InverseConfig(history=1))["history"] == 1


def test_many_samples_are_decoded_in_chunks_into_the_images_of_one_pass() -> None:
    torch.manual_seed(0)
    cvae = CVAE(32, 4, (8, 16, 32)).eval()
    context, n = torch.rand(1, 3, 32, 32), CVAE.decode_chunk * 2 + 7
    with torch.no_grad():
        images = cvae.sample(context, n, torch.Generator().manual_seed(3))
        h = cvae.context_encoder(context)
        p_mu, p_logvar = cvae.prior(h).chunk(2, dim=1)
        noise = torch.randn(n, 4, generator=torch.Generator().manual_seed(3))
        z = p_mu + noise * (0.5 * p_logvar.clamp(*LOGVAR_RANGE)).exp()
        one_pass = decode(cvae, z, context, True)
        errors = cvae.reencoding_error(images, context)
        recon = cvae.reconstruct(images, context.expand(n, -1, -1, -1))
        one_pass_errors = ((recon - images) ** 2).flatten(1).sum(1)
    assert images.shape == (n, 3, 32, 32)
    assert torch.allclose(images, one_pass, atol=1e-6)
    assert torch.allclose(errors, one_pass_errors, rtol=1e-4, atol=1e-6)


def test_the_latent_reencoding_error_is_the_prior_scaled_distance_to_the_posterior_mean() -> None:
    torch.manual_seed(0)
    cvae = CVAE(32, 4, (8, 16, 32)).eval()
    context, n = torch.rand(1, 3, 32, 32), CVAE.decode_chunk + 5
    images, latents = cvae.sample_with_latents(context, n, torch.Generator().manual_seed(3))
    errors = cvae.latent_reencoding_error(images, latents, context)
    expected = (((cvae.latents_of(images, context) - latents) / cvae.prior_std(context)) ** 2).sum(1)
    assert torch.allclose(images, cvae.sample(context, n, torch.Generator().manual_seed(3)))
    assert errors.shape == (n,) and torch.allclose(errors, expected, rtol=1e-4, atol=1e-6)
    assert cvae.latent_reencoding_error(images, cvae.latents_of(images, context), context).abs().max() < 1e-8


def full_resolution_macs(cvae: CVAE) -> int:
    """Multiply-adds per image of the decoder's two convolutions at full resolution."""
    mix, _, paint = cvae.decoder.out
    pixels = 32 * 32
    return sum(pixels * conv.weight.numel() for conv in (mix, paint))


def test_a_narrow_decoder_does_less_full_resolution_arithmetic_and_is_rebuilt_as_it_was_trained() -> None:
    torch.manual_seed(0)
    preset = CVAE(32, 4, (8, 16, 32))
    narrow = CVAE(32, 4, (8, 16, 32), decoder_width=4, mix_kernel=1)
    assert narrow.decoder.out[0].kernel_size == (1, 1)
    assert narrow.decoder.out[2].in_channels == 4
    assert full_resolution_macs(narrow) * 6 < full_resolution_macs(preset)
    rebuilt = build("cvae", narrow.hparams)
    rebuilt.load_state_dict(narrow.state_dict())
    z, context = torch.randn(5, 4), torch.rand(1, 3, 32, 32)
    with torch.no_grad():
        images = decode(narrow, z, context, True)
        assert images.shape == (5, 3, 32, 32)
        assert torch.equal(images, decode(rebuilt, z, context, True))  # type: ignore[arg-type]


def test_the_preset_decoder_keeps_its_hyperparameters_and_cache_key() -> None:
    assert CVAE(32, 4, (8, 16, 32)).hparams == {"image_size": 32, "latent_dim": 4, "channels": [8, 16, 32]}
    assert not {"decoder_width", "mix_kernel"} & set(as_params(CvaeConfig()))
    narrow = as_params(CvaeConfig(decoder_width=16, mix_kernel=1))
    assert (narrow["decoder_width"], narrow["mix_kernel"]) == (16, 1)
