"""Graph nodes drawn from a dataset's frames, and an energy model trained without a CVAE."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo, Store
from stages.core.config import CollectConfig, CpcConfig
from stages.data.collect import collect
from stages.data.images import resize
from stages.planning.frame_nodes import frame_nodes
from stages.settings.presets import preset_config
from stages.training.train_cpc import train_cpc
from stages.training.training_run import TrainingRun
from tests.helpers import CPU


@pytest.fixture(scope="module")
def arm_store(tmp_path_factory: pytest.TempPathFactory) -> tuple[Store, ArtifactInfo]:
    store = Store(tmp_path_factory.mktemp("arm-frames"))
    config = preset_config(CollectConfig, "tiny", "arm", n_trajectories=3, trajectory_length=5)
    return store, collect(store, "arm", config, seed=0).info


def test_frames_are_distinct_dataset_frames_drawn_by_seed(arm_store: tuple[Store, ArtifactInfo]) -> None:
    store, dataset = arm_store
    first = frame_nodes(store, dataset, 10, seed=3, image_size=32).info
    with h5py.File(dataset.path, "r") as f:
        observations = f["observations"][()].reshape(-1, 64, 64, 3)
        context = f["contexts/images"][0]
    with h5py.File(first.path, "r") as f:
        flat, images = f["frames"][()], f["images"][()]
        np.testing.assert_array_equal(f["context"][0], resize(context, 32))
    assert len(np.unique(flat)) == 10 and images.shape == (10, 32, 32, 3)
    np.testing.assert_array_equal(images, resize(observations[flat], 32))
    assert frame_nodes(store, dataset, 10, seed=3, image_size=32).cached
    other = frame_nodes(store, dataset, 10, seed=4, image_size=32).info
    with h5py.File(other.path, "r") as f:
        assert not np.array_equal(f["frames"][()], flat)


def test_frame_count_must_fit_the_dataset(arm_store: tuple[Store, ArtifactInfo]) -> None:
    store, dataset = arm_store
    with pytest.raises(HtmError, match="between 2 and the dataset's 18 frames"):
        frame_nodes(store, dataset, 19, seed=0, image_size=32)


def test_energy_model_trains_without_cvae_only_on_real_frames(arm_store: tuple[Store, ArtifactInfo]) -> None:
    store, dataset = arm_store
    config = preset_config(CpcConfig, "tiny", "arm", epochs=1, batches_per_epoch=2)
    assert config.hallucinated_negatives == 0 and config.plausibility_weight == 0.0
    outcome = train_cpc(TrainingRun(store, 0, CPU), dataset, None, config)
    assert set(outcome.info.inputs) == {"dataset"}
    again = train_cpc(TrainingRun(store, 0, CPU, force=True), dataset, None, config)
    assert not again.cached and "accuracy" in again.info.summary
    assert again.info.summary == outcome.info.summary, "the same seed trains the same model"
    with pytest.raises(HtmError, match="without a CVAE"):
        train_cpc(TrainingRun(store, 0, CPU), dataset, None, preset_config(CpcConfig, "tiny"))
