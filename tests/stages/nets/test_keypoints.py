"""The keypoint encoder: a spatial softmax reads off where a feature lies, and the networks that use it are
rebuilt from their stored hyperparameters."""

from __future__ import annotations

import pytest
import torch

from stages.nets.connectivity import Connectivity
from stages.nets.cvae import CVAE
from stages.nets.factory import build
from stages.nets.inverse import InverseModel
from stages.nets.keypoints import SpatialSoftmax, add_coordinates, coordinate_grid


def test_the_spatial_softmax_gives_the_position_of_a_peak() -> None:
    softmax = SpatialSoftmax(1, 1)
    with torch.no_grad():
        softmax.maps.weight.fill_(1.0)
        softmax.maps.bias.zero_()
    maps = torch.zeros(2, 1, 9, 9)
    maps[0, 0, 2, 6] = 50.0
    maps[1, 0, 8, 0] = 50.0
    ys, xs = coordinate_grid(9, 9, torch.device("cpu"))
    points = softmax(maps)
    assert points[0].tolist() == pytest.approx([xs[2 * 9 + 6].item(), ys[2 * 9 + 6].item()], abs=1e-4)
    assert points[1].tolist() == pytest.approx([-1.0, 1.0], abs=1e-4)


def test_a_hotter_temperature_spreads_the_keypoint_towards_the_centre() -> None:
    softmax = SpatialSoftmax(1, 1)
    with torch.no_grad():
        softmax.maps.weight.fill_(1.0)
        softmax.maps.bias.zero_()
        softmax.log_temperature.fill_(5.0)
    maps = torch.zeros(1, 1, 9, 9)
    maps[0, 0, 0, 0] = 10.0
    assert softmax(maps).abs().max() < 0.1


def test_coordinate_channels_run_from_minus_one_to_one() -> None:
    x = add_coordinates(torch.zeros(1, 3, 4, 5))
    assert x.shape == (1, 5, 4, 5)
    assert x[0, 3, 0].tolist() == pytest.approx([-1.0, -0.5, 0.0, 0.5, 1.0])
    assert x[0, 4, :, 0].tolist() == pytest.approx([-1.0, -1 / 3, 1 / 3, 1.0])


def test_the_keypoint_energy_model_trains_and_is_rebuilt_from_its_hyperparameters() -> None:
    torch.manual_seed(0)
    model = Connectivity(16, 8, (8, 8), encoder="keypoints", keypoints=4)
    obs, context = torch.rand(3, 3, 16, 16), torch.rand(3, 3, 16, 16)
    z = model.embed(obs, context)
    assert z.shape == (3, 8)
    z.sum().backward()
    assert model.encoder.softmax.log_temperature.grad is not None
    rebuilt = build("connectivity", model.hparams)
    rebuilt.load_state_dict(model.state_dict())
    assert torch.equal(rebuilt.embed(obs, context), model.embed(obs, context))


def test_the_keypoint_inverse_model_is_rebuilt_and_the_convolutional_one_keeps_its_hyperparameters() -> None:
    model = InverseModel(16, (8, 8), 2, 0.5, encoder="keypoints", keypoints=4)
    assert model.hparams["encoder"] == "keypoints" and model.hparams["keypoints"] == 4
    rebuilt = build("inverse", model.hparams)
    rebuilt.load_state_dict(model.state_dict())
    images = [torch.rand(2, 3, 16, 16) for _ in range(3)]
    actions = model(*images)
    assert actions.shape == (2, 2) and float(actions.detach().abs().max()) <= 0.5
    assert torch.equal(rebuilt(*images), actions)
    assert "encoder" not in InverseModel(16, (8, 8), 2, 0.5).hparams


def test_keypoints_beside_convolutions_start_from_the_cvae_and_are_rebuilt_with_their_widths() -> None:
    torch.manual_seed(0)
    cvae = CVAE(16, 4, (8, 8))
    model = Connectivity(16, 8, (8, 8), encoder="both", keypoints=4, keypoint_channels=(4, 6))
    model.init_encoder_from(cvae)
    assert torch.equal(model.encoder.trunk[0].weight, cvae.posterior.trunk[0].weight)
    assert model.encoder.points.softmax.maps.in_channels == 6
    obs, context = torch.rand(3, 3, 16, 16), torch.rand(3, 3, 16, 16)
    z = model.embed(obs, context)
    z.sum().backward()
    assert model.encoder.points.softmax.log_temperature.grad is not None
    assert model.encoder.trunk[0].weight.grad is not None
    rebuilt = build("connectivity", model.hparams)
    rebuilt.load_state_dict(model.state_dict())
    assert torch.equal(rebuilt.embed(obs, context), z)


def test_the_inverse_model_sees_keypoints_beside_convolutions() -> None:
    model = InverseModel(16, (8, 8), 2, 0.5, encoder="both", keypoints=4, keypoint_channels=(4, 6))
    rebuilt = build("inverse", model.hparams)
    rebuilt.load_state_dict(model.state_dict())
    images = [torch.rand(2, 3, 16, 16) for _ in range(3)]
    assert torch.equal(rebuilt(*images), model(*images))


def test_an_unknown_encoder_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown encoder 'dense'"):
        Connectivity(16, 8, (8, 8), encoder="dense")
