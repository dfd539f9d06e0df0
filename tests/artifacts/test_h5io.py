import warnings
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import read_module, write_array, write_images, write_module


def test_floats_are_stored_as_float32_and_out_of_range_values_become_infinite(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "a.h5", "w") as f, warnings.catch_warnings():
        warnings.simplefilter("error")
        write_array(f, "x", np.array([1e300, -1e300, 1.5]))
    with h5py.File(tmp_path / "a.h5", "r") as f:
        stored = f["x"][()]
    assert stored.dtype == np.float32
    assert stored.tolist() == [np.inf, -np.inf, 1.5]


def test_new_datasets_are_chunked_with_checksums_and_big_ones_compressed(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "a.h5", "w") as f:
        write_images(f, "images", np.zeros((5, 8, 8, 3), np.uint8))
        write_array(f, "small", np.arange(10.0))
        write_array(f, "matrix", np.ones((200, 200)))
        write_array(f, "scalar", np.array(3.0))
    with h5py.File(tmp_path / "a.h5", "r") as f:
        assert all(f[name].fletcher32 and f[name].chunks for name in ("images", "small", "matrix"))
        assert f["images"].compression == "lzf" and f["matrix"].compression == "lzf"
        assert f["matrix"].shuffle and f["small"].compression is None
        assert f["scalar"][()] == 3.0 and not f["scalar"].fletcher32
        assert f["matrix"][()].sum() == 200 * 200


def test_network_weights_round_trip_with_checksums(tmp_path: Path) -> None:
    import torch

    module = torch.nn.Sequential(torch.nn.Linear(3, 4), torch.nn.BatchNorm1d(4))
    with h5py.File(tmp_path / "m.h5", "w") as f:
        write_module(f.create_group("model"), module, {"width": 4})
    with h5py.File(tmp_path / "m.h5", "r") as f:
        assert f["model/0.weight"].fletcher32
        hparams, state = read_module(f["model"])
    assert hparams == {"width": 4}
    assert all(torch.equal(state[k], v) for k, v in module.state_dict().items())


def test_variable_length_strings_are_stored_without_filters(tmp_path: Path) -> None:
    labels = np.array(["easy", "hard"]).astype(h5py.string_dtype())
    with h5py.File(tmp_path / "a.h5", "w") as f:
        write_array(f, "labels", labels)
    with h5py.File(tmp_path / "a.h5", "r") as f:
        assert [x.decode() for x in f["labels"][()]] == ["easy", "hard"]
        assert not f["labels"].fletcher32
