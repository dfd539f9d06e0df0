"""Training on a window of contexts, for a dataset larger than its memory budget."""

import dataclasses
import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from artifacts.store import read_info
from stages.core.config import CpcConfig, InverseConfig, MemoryConfig
from stages.core.window import Window
from stages.data.datasets import load_frames
from stages.nets.inverse import InverseModel
from stages.settings.presets import preset_config
from stages.training.loop import train
from stages.training.train_cpc import train_cpc
from stages.training.train_inverse import inverse_step, train_inverse
from stages.training.training_run import TrainingRun
from tests.helpers import CPU, htm_in_process

CONTEXT_GIB = 6 * 11 * 3 * 32 * 32 / 2**30
"""One context of the tiny dataset at 32 px: 6 trajectories of 11 frames."""


def test_a_budget_the_dataset_fits_trains_under_the_same_key(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    config, memory = preset_config(InverseConfig, "tiny"), MemoryConfig(memory_budget=1.0)
    outcome = train_inverse(TrainingRun(store, 0, CPU, memory=memory), tiny_pipeline.dataset, config)
    assert outcome.cached and outcome.info.id == tiny_pipeline.inverse.id


def test_training_on_a_window_of_contexts_runs_under_its_own_key(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    memory = MemoryConfig(memory_budget=2.5 * CONTEXT_GIB, rotate_every=5)
    config = preset_config(CpcConfig, "tiny")
    outcome = train_cpc(
        TrainingRun(store, 0, CPU, memory=memory), tiny_pipeline.dataset, tiny_pipeline.cvae, config
    )
    assert not outcome.cached
    assert outcome.info.params["window"] == {"contexts": 2, "rotate_every": 5}
    assert outcome.info.key != tiny_pipeline.connectivity.key
    with h5py.File(outcome.info.path, "r") as f:
        losses = f["epoch_losses"][()]
        weights = f["model/W"][()]
    assert len(losses) == config.epochs and np.isfinite(losses).all() and np.isfinite(weights).all()
    dataset, cvae = tiny_pipeline.dataset, tiny_pipeline.cvae
    again = train_cpc(TrainingRun(store, 0, CPU, True, memory), dataset, cvae, config)
    assert not again.cached and {"accuracy", "plausible_samples"} <= set(again.info.summary)
    assert again.info.summary == outcome.info.summary, "the same seed and window train the same model"
    with h5py.File(again.info.path, "r") as f:
        np.testing.assert_array_equal(f["epoch_losses"][()], losses)
        np.testing.assert_array_equal(f["model/W"][()], weights)


def windowed_inverse(dataset, work: Path, epochs: int) -> torch.nn.Module:
    config = dataclasses.replace(preset_config(InverseConfig, "tiny", precision="fp32"), epochs=epochs)
    frames = load_frames(dataset, config.image_size, Window(contexts=2, rotate_every=3))
    torch.manual_seed(0)
    model = InverseModel(config.image_size, config.channels, 2, 0.05)
    train(
        model,
        inverse_step(model, frames, config, CPU),
        epochs=epochs,
        batches_per_epoch=4,
        lr=config.lr,
        seed=0,
        work_dir=work,
        label="t",
        before_update=frames.at_update,
    )
    return model


def test_resumed_windowed_training_equals_uninterrupted_training(tiny_pipeline, tmp_path: Path) -> None:
    straight = windowed_inverse(tiny_pipeline.dataset, tmp_path / "a", epochs=4)
    windowed_inverse(tiny_pipeline.dataset, tmp_path / "b", epochs=2)
    resumed = windowed_inverse(tiny_pipeline.dataset, tmp_path / "b", epochs=4)
    for a, b in zip(straight.state_dict().values(), resumed.state_dict().values(), strict=True):
        assert torch.equal(a, b)


@pytest.mark.slow
def test_the_training_commands_take_a_memory_budget(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store").root
    budget = ["--memory-budget", str(2.5 * CONTEXT_GIB), "--rotate-every", "5", "--epochs", "1"]
    result = htm_in_process("train-inverse", "--preset", "tiny", *budget, "--json", "--quiet", store=store)
    assert result.returncode == 0, result.stderr
    output = json.loads(result.stdout)
    assert not output["cached"] and output["id"] != tiny_pipeline.inverse.id
    assert read_info(Path(output["artifact"])).params["window"] == {"contexts": 2, "rotate_every": 5}
