"""Shared fixtures: a tiny trained pipeline, built once per test session."""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# One torch thread per test process and per command it starts: `make test` runs a test process per core, and
# each one's networks are small, so more threads only contend for the same cores.
os.environ.setdefault("OMP_NUM_THREADS", "1")

from artifacts.store import ArtifactInfo, Store  # noqa: E402
from stages.core.config import CollectConfig, CpcConfig, CvaeConfig, InverseConfig
from stages.data.collect import collect
from stages.settings.presets import preset_config
from stages.training.train_cpc import train_cpc
from stages.training.train_cvae import train_cvae
from stages.training.train_inverse import train_inverse
from stages.training.training_run import TrainingRun
from tests.helpers import CPU
from tests.shared import built_once, shared_folder


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The slow tests first, so that test processes (`-n`) do not end with one of them running alone."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)


@dataclass(frozen=True)
class TinyPipeline:
    root: Path
    dataset: ArtifactInfo
    cvae: ArtifactInfo
    connectivity: ArtifactInfo
    inverse: ArtifactInfo

    def copy_store(self, destination: Path) -> Store:
        shutil.copytree(self.root, destination)
        return Store(destination)


@pytest.fixture(scope="session")
def tiny_pipeline(tmp_path_factory: pytest.TempPathFactory) -> TinyPipeline:
    """Block-wall's tiny pipeline, trained by the first test process to ask; the others find it cached.
    Tests read it in place and write only to copies (`copy_store`)."""
    folder = shared_folder(tmp_path_factory, "tiny-store")
    root = folder / "store"
    with built_once(folder):
        store = Store(root)
        dataset = collect(store, "wall", preset_config(CollectConfig, "tiny"), seed=0).info
        cvae = train_cvae(TrainingRun(store, 0, CPU), dataset, preset_config(CvaeConfig, "tiny")).info
        connectivity = train_cpc(
            TrainingRun(store, 0, CPU), dataset, cvae, preset_config(CpcConfig, "tiny")
        ).info
        inverse = train_inverse(
            TrainingRun(store, 0, CPU), dataset, preset_config(InverseConfig, "tiny")
        ).info
    return TinyPipeline(root, dataset, cvae, connectivity, inverse)


@pytest.fixture
def store(tmp_path: Path) -> Store:
    return Store(tmp_path / "store")
