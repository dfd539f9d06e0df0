import h5py
import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from stages.core.config import MemoryConfig
from stages.core.window import Window, plan_window
from stages.data.datasets import ContextWindow, load_frames, steps_ahead
from stages.data.images import resize


def whole_dataset_at(path, image_size: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The frames as read before loading went context by context: all at once, resized, then transposed."""
    with h5py.File(path, "r") as f:
        observations = resize(f["observations"][()], image_size)
        contexts = resize(f["contexts/images"][()], image_size)
        actions = torch.from_numpy(f["actions"][()])
    as_uint8 = lambda a: torch.from_numpy(np.ascontiguousarray(np.moveaxis(a, -1, -3)))  # noqa: E731
    return as_uint8(observations), as_uint8(contexts), actions


def context_bytes(frames_shape: tuple[int, ...]) -> int:
    return int(np.prod(frames_shape[1:]))


@pytest.mark.parametrize("image_size", [32, 64])
def test_loading_context_by_context_equals_loading_everything_at_once(tiny_pipeline, image_size) -> None:
    frames = load_frames(tiny_pipeline.dataset, image_size)
    observations, contexts, actions = whole_dataset_at(tiny_pipeline.dataset.path, image_size)
    assert isinstance(frames.observations, torch.Tensor)
    assert frames.observations.shape == observations.shape == (6, 6, 11, 3, image_size, image_size)
    assert torch.equal(frames.observations, observations)
    assert torch.equal(frames.contexts, contexts) and torch.equal(frames.actions, actions)


def test_a_budget_the_dataset_fits_keeps_every_context_in_memory(tiny_pipeline) -> None:
    dataset = tiny_pipeline.dataset
    whole = 6 * context_bytes((6, 6, 11, 3, 32, 32)) / 2**30
    assert plan_window(dataset, 32, MemoryConfig()) is None
    assert plan_window(dataset, 32, MemoryConfig(memory_budget=whole)) is None
    assert plan_window(dataset, 32, MemoryConfig(memory_budget=whole * 0.99)) == Window(5, 200)
    assert plan_window(dataset, 32, MemoryConfig(memory_budget=whole * 0.4, rotate_every=7)) == Window(2, 7)


def test_a_budget_below_one_context_is_refused(tiny_pipeline) -> None:
    with pytest.raises(HtmError, match="one context's frames take 0.2 MiB at 32 px"):
        plan_window(tiny_pipeline.dataset, 32, MemoryConfig(memory_budget=1e-4))


def test_windowed_sampling_draws_only_resident_contexts_and_rotates_through_all(tiny_pipeline) -> None:
    window = Window(contexts=3, rotate_every=5)
    frames = load_frames(tiny_pipeline.dataset, 32, window)
    whole = load_frames(tiny_pipeline.dataset, 32)
    rng = np.random.default_rng(0)
    seen: set[int] = set()
    for update in range(40):
        frames.at_update(update)
        resident = frames.resident
        assert len(resident) == 3 and np.array_equal(resident, window.resident_at(update, 6))
        c, j, t, k = frames.sample_index(rng, 64, max_ahead=2)
        assert set(c) <= set(resident)
        assert set(frames.sample_contexts(rng, 64)) <= set(resident)
        assert set(frames.choose_contexts(rng, 2)) <= set(resident)
        assert torch.equal(frames.observations[c, j, t + k], whole.observations[c, j, t + k])
        seen |= set(c.tolist())
    assert seen == set(range(6))


def test_the_window_moves_on_by_a_quarter_every_rotate_every_updates() -> None:
    window = Window(contexts=8, rotate_every=10)
    assert window.resident_at(0, 20).tolist() == list(range(8))
    assert window.resident_at(9, 20).tolist() == list(range(8))
    assert window.resident_at(10, 20).tolist() == list(range(2, 10))
    assert window.resident_at(90, 20).tolist() == [18, 19, 0, 1, 2, 3, 4, 5]


def test_frames_of_a_context_not_in_memory_cannot_be_indexed(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 32, Window(contexts=2, rotate_every=5))
    assert isinstance(frames.observations, ContextWindow)
    assert frames.observations.shape == (6, 6, 11, 3, 32, 32)
    assert frames.observations[np.array([0, 1]), 0, 0].shape == (2, 3, 32, 32)
    with pytest.raises(IndexError, match="not in memory"):
        frames.observations[np.array([0, 2]), 0, 0]


def test_visiting_each_context_reads_them_all_and_restores_the_window(tiny_pipeline) -> None:
    frames = load_frames(tiny_pipeline.dataset, 32, Window(contexts=4, rotate_every=5))
    whole = load_frames(tiny_pipeline.dataset, 32)
    frames.at_update(5)
    before = frames.resident.copy()
    visited = []
    for c in frames.each_context():
        assert torch.equal(frames.observations[c], whole.observations[c])
        visited.append(c)
    assert visited == list(range(6)) == list(whole.each_context())
    assert np.array_equal(frames.resident, before)
    assert torch.equal(frames.observations[before, 1], whole.observations[before, 1])


@pytest.mark.parametrize("decay", [0.5, 0.8, 1.5])
def test_steps_ahead_follow_a_geometric_law_cut_at_each_entry(decay: float) -> None:
    choices = np.repeat([1, 4, 10], 40_000)
    drawn = steps_ahead(np.random.default_rng(0), choices, decay)
    assert np.all(drawn[choices == 1] == 0)
    for m in (4, 10):
        weights = decay ** np.arange(m)
        expected = weights / weights.sum()
        seen = np.bincount(drawn[choices == m], minlength=m) / 40_000
        assert len(seen) == m and np.allclose(seen, expected, atol=0.01), (m, seen, expected)


def test_steps_ahead_at_decay_one_draw_as_the_uniform_sampler_did() -> None:
    choices = np.array([3, 7, 1, 10] * 50)
    uniform = (np.random.default_rng(4).random(len(choices)) * choices).astype(np.int64)
    assert np.array_equal(steps_ahead(np.random.default_rng(4), choices, 1.0), uniform)
