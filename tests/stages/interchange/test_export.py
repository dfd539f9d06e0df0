"""An htm dataset exported in each format and imported again is the same dataset, and trains the same."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from artifacts.h5io import read_module
from artifacts.store import Store
from stages.core.config import InverseConfig
from stages.interchange.config import ImportConfig
from stages.interchange.export import export_dataset
from stages.interchange.import_stage import import_dataset
from stages.settings.presets import preset_config
from stages.training.train_inverse import train_inverse
from stages.training.training_run import TrainingRun
from tests.helpers import CPU

ARRAYS = ("observations", "actions", "states", "contexts/images", "contexts/params")
LAYOUT_FORMATS = ("folder", "ogbench", "robomimic")


@pytest.mark.parametrize("fmt", LAYOUT_FORMATS)
def test_export_then_import_gives_the_same_arrays(
    fmt: str, tiny_pipeline, store: Store, tmp_path: Path
) -> None:
    original = tiny_pipeline.dataset
    summary = export_dataset(original, fmt, tmp_path / "out")
    assert summary["episodes"] == 36 and (tmp_path / "out" / "htm.json").is_file()
    again = import_dataset(store, fmt, tmp_path / "out", ImportConfig()).info
    assert again.domain == "wall"
    with h5py.File(original.path, "r") as a, h5py.File(again.path, "r") as b:
        for name in ARRAYS:
            np.testing.assert_array_equal(a[name][()], b[name][()], err_msg=name)
        assert a.attrs["domain_metadata"] == b.attrs["domain_metadata"]


def test_a_reimported_dataset_trains_the_same_network(tiny_pipeline, store: Store, tmp_path: Path) -> None:
    export_dataset(tiny_pipeline.dataset, "ogbench", tmp_path / "out")
    again = import_dataset(store, "ogbench", tmp_path / "out", ImportConfig()).info
    config = preset_config(InverseConfig, "tiny", "wall")
    retrained = train_inverse(TrainingRun(store, 0, CPU), again, config).info
    with h5py.File(tiny_pipeline.inverse.path, "r") as a, h5py.File(retrained.path, "r") as b:
        _, weights = read_module(a["model"])
        _, again_weights = read_module(b["model"])
    assert weights.keys() == again_weights.keys() and weights
    for name, tensor in weights.items():
        assert torch.equal(tensor, again_weights[name]), name


def test_an_export_never_writes_into_a_folder_that_holds_files(tiny_pipeline, tmp_path: Path) -> None:
    out = tmp_path / "busy"
    out.mkdir()
    (out / "keep.txt").write_text("mine\n")
    with pytest.raises(HtmError, match="not an empty folder"):
        export_dataset(tiny_pipeline.dataset, "folder", out)
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_an_imported_dataset_exports_its_source_episodes_again(store: Store, tmp_path: Path) -> None:
    from tests.stages.interchange.recordings import dot_episodes, write_robomimic

    source = write_robomimic(dot_episodes((7, 12, 6, 8)), tmp_path / "rm")
    config = ImportConfig(length=5, held_out=1, state_key="robot0_eef_pos")
    first = import_dataset(store, "robomimic", source, config).info
    export_dataset(first, "minari", tmp_path / "out")
    again = import_dataset(store, "minari", tmp_path / "out", ImportConfig(length=5, held_out=1)).info
    with h5py.File(first.path, "r") as a, h5py.File(again.path, "r") as b:
        assert b["trajectories/first_step"][0].tolist() == [
            0,
            1,
            0,
            5,
            6,
            0,
        ]  # 7 frames: 0-5, 1-6; 12: 0-5, 5-10, 6-11
        for name in (
            *ARRAYS,
            "trajectories/episode",
            "trajectories/first_step",
            "held_out/frames",
            "held_out/actions",
        ):
            np.testing.assert_array_equal(a[name][()], b[name][()], err_msg=name)
