import numpy as np
import pytest
import torch

from stages.core.config import CvaeConfig
from stages.core.params import as_params
from stages.nets.factory import build
from stages.nets.object_cvae import ObjectCVAE, pixel_grid
from stages.settings.presets import preset_config

SIZE = 16
GREY = (0.8, 0.8, 0.8)
BLUE = (0.1, 0.2, 0.9)
L_SHAPE = [(4, 4), (4, 5), (5, 4), (6, 4)]
"""(row, col) pixels of an L of four: three down and one to the right."""


def scene(pixels: list[tuple[int, int]]) -> torch.Tensor:
    """(1, 3, SIZE, SIZE): a grey table with a red wall column and blue agent pixels."""
    image = torch.tensor(GREY)[:, None, None].repeat(1, SIZE, SIZE)
    image[:, :, 12] = torch.tensor((0.8, 0.0, 0.0))[:, None]
    for row, col in pixels:
        image[:, row, col] = torch.tensor(BLUE)
    return image[None]


def model_with_background() -> ObjectCVAE:
    torch.manual_seed(0)
    model = ObjectCVAE(SIZE, 4, (8, 16))
    shifted = [scene([(r + dr, c + dc) for r, c in L_SHAPE]) for dr, dc in ((0, 0), (6, 2), (2, 6), (8, 7))]
    model.set_background(torch.cat(shifted))
    return model.eval()


def pixel_position(row: float, col: float) -> torch.Tensor:
    """(x, y) in [-1, 1] of a pixel, as the model's grid has it."""
    grid = pixel_grid(SIZE)
    return torch.stack([grid[0, 0, 0] + col * 2 / (SIZE - 1), grid[0, 0, 1] + row * 2 / (SIZE - 1)])


def test_the_background_is_the_scene_without_its_agents() -> None:
    model = model_with_background()
    np.testing.assert_allclose(model.background, scene([])[0], atol=1e-6)


def test_the_posterior_places_the_agent_where_it_is_seen() -> None:
    model = model_with_background()
    moved = scene([(r + 5, c + 3) for r, c in L_SHAPE])
    mu, _ = model.posterior_params(moved, scene(L_SHAPE))
    rows, cols = zip(*L_SHAPE, strict=True)
    centre = pixel_position(float(np.mean(rows)) + 5, float(np.mean(cols)) + 3)
    torch.testing.assert_close(mu[0, :2], centre, atol=0.02, rtol=0)


def test_rendering_moves_and_turns_the_contexts_own_agent() -> None:
    model = model_with_background()
    context = scene(L_SHAPE)
    target = pixel_position(10.0, 6.0)
    with torch.no_grad():
        own_pose = torch.cat([model.centre(model.agent_mask(context))[0], torch.zeros(2)])
        same = model.render(own_pose[None], context)
        moved = model.render(torch.cat([target, torch.tensor([0.5, 0.0])])[None], context)
    torch.testing.assert_close(same, context, atol=0.02, rtol=0)
    mask = model.agent_mask(moved)
    assert float(mask.sum()) == pytest.approx(len(L_SHAPE), abs=0.6)  # the same four cells, turned
    torch.testing.assert_close(model.centre(mask)[0], target, atol=0.05, rtol=0)
    old_place = model.agent_mask(moved)[0, 0, 4:7, 4:6]
    assert float(old_place.max()) < 0.1  # erased where the context had it
    assert torch.allclose(moved[0, :, :, 12], context[0, :, :, 12])  # the wall stays


def test_a_saved_object_cvae_is_rebuilt_as_one() -> None:
    model = model_with_background()
    rebuilt = build("cvae", model.hparams)
    rebuilt.load_state_dict(model.state_dict())
    assert isinstance(rebuilt, ObjectCVAE)
    torch.testing.assert_close(rebuilt.background, model.background)


def test_the_paint_decoder_leaves_cache_keys_as_they_were() -> None:
    assert "decoder" not in as_params(CvaeConfig())
    assert as_params(preset_config(CvaeConfig, "quick", "insertion"))["decoder"] == "object"


def test_the_object_decoder_renders_the_same_samples_in_passes_of_any_size() -> None:
    model, context = model_with_background(), scene(L_SHAPE)
    n = ObjectCVAE.decode_chunk + 9
    with torch.no_grad():
        own, own_latents = model.sample_with_latents(context, n, torch.Generator().manual_seed(5))
        model.decode_chunk = 7
        small, small_latents = model.sample_with_latents(context, n, torch.Generator().manual_seed(5))
    assert own.shape == (n, 3, SIZE, SIZE)
    assert torch.equal(own_latents, small_latents) and torch.allclose(own, small, atol=1e-6)
