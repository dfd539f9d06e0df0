from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import torch

from stages.core.config import InverseConfig
from stages.data.datasets import Frames
from stages.nets.inverse import InverseModel
from stages.settings.presets import preset_config
from stages.settings.specs import inverse_spec
from stages.training.frame_kinds import FrameKinds


def kind_of_state(states: np.ndarray) -> np.ndarray:
    """The toy's kind: 1 where the state's first number is positive."""
    return (states[..., 0] > 0).astype(np.int64)


def dataset_of(path: Path, states: np.ndarray) -> SimpleNamespace:
    with h5py.File(path, "w") as f:
        f["states"] = states
    return SimpleNamespace(path=path)


def toy(tmp_path: Path, trajectories: int = 10, steps: int = 4) -> tuple[FrameKinds, Frames]:
    """Frames whose kind shows as brightness: kind 1 frames are bright, kind 0 dark, one in four bright."""
    rng = np.random.default_rng(0)
    kinds = (rng.random((1, trajectories, steps + 1)) < 0.25).astype(np.int64)
    states = np.where(kinds[..., None] == 1, 1.0, -1.0) * np.ones((1, 1, 1, 2))
    frame_kinds = FrameKinds.read(dataset_of(tmp_path / "d.h5", states), kind_of_state)  # type: ignore[arg-type]
    level = np.where(kinds == 1, 200, 40).astype(np.uint8)
    noise = rng.integers(0, 30, (1, trajectories, steps + 1, 3, 8, 8))
    observations = torch.from_numpy((level[..., None, None, None] + noise).astype(np.uint8))
    frames = Frames(
        observations, torch.zeros(1, 3, 8, 8, dtype=torch.uint8), torch.zeros(1, trajectories, steps, 2), {}
    )
    return frame_kinds, frames


def test_each_kind_weighs_alike_over_the_training_trajectories(tmp_path: Path) -> None:
    kinds, _ = toy(tmp_path)
    training = kinds.kinds[:, np.arange(kinds.kinds.shape[1]) % 5 != 0].reshape(-1)
    weighted = np.bincount(training, minlength=2) * kinds.weights.numpy()
    assert kinds.classes == 2
    assert weighted[0] == weighted[1] > 0


def test_held_out_trajectories_are_kept_out_of_the_loss(tmp_path: Path) -> None:
    kinds, _ = toy(tmp_path)
    index = (np.zeros(4, np.int64), np.array([0, 1, 5, 6]), np.zeros(4, np.int64), np.ones(4, np.int64))
    labels, training = kinds.of_ends(index)
    assert labels.tolist() == [*kinds.kinds[0, [0, 1, 5, 6], 0], *kinds.kinds[0, [0, 1, 5, 6], 1]]
    assert training.tolist() == [0, 1, 0, 1] * 2


def test_the_kind_head_learns_kinds_it_can_see_and_is_measured_on_held_out_trajectories(
    tmp_path: Path,
) -> None:
    kinds, frames = toy(tmp_path)
    torch.manual_seed(0)
    model = InverseModel(8, (4,), 2, 1.0, kind_classes=2)
    before = kinds.held_out(model, frames, torch.device("cpu"))
    model.train()
    optimiser = torch.optim.Adam(model.parameters(), 3e-3)
    rng = np.random.default_rng(1)
    for _ in range(150):
        index = frames.sample_index(rng, 32, 1)
        c, j, t, k = index
        images = torch.cat([frames.observations[c, j, t], frames.observations[c, j, t + k]]).float() / 255
        loss = kinds.loss(model, images, *kinds.of_ends(index))  # type: ignore[arg-type]
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    after = kinds.held_out(model, frames, torch.device("cpu"))
    assert after["kind_accuracy"] == 1.0 and after["kind_accuracy_0"] == after["kind_accuracy_1"] == 1.0
    assert min(before["kind_accuracy_0"], before["kind_accuracy_1"]) < 1.0


def test_the_kind_head_enters_the_key_only_when_on() -> None:
    dataset = SimpleNamespace(domain="arm")
    on = inverse_spec(dataset, preset_config(InverseConfig, "quick", "arm"), 0).params  # type: ignore[arg-type]
    assert on["kind_head"] is True
    off = inverse_spec(dataset, preset_config(InverseConfig, "quick", "wall"), 0).params  # type: ignore[arg-type]
    assert "kind_head" not in off
