import warnings
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import (
    create_array,
    create_images,
    fill_rows,
    read_module,
    write_array,
    write_images,
    write_module,
)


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


def test_datasets_filled_in_parts_are_stored_as_those_written_whole(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    images = rng.integers(0, 256, (5, 3, 40, 8, 8, 3), dtype=np.uint8)
    states = np.concatenate([rng.normal(size=(5, 3000, 2)), np.full((1, 3000, 2), 1e300)])
    with h5py.File(tmp_path / "whole.h5", "w") as f:
        write_images(f, "images", images)
        write_array(f, "states", states)
    with h5py.File(tmp_path / "parts.h5", "w") as f:
        fill_rows(create_images(f, "images", images.shape), lambda i: images[i])
        fill_rows(create_array(f, "states", states.shape, states.dtype), lambda i: states[i])
    with h5py.File(tmp_path / "whole.h5", "r") as a, h5py.File(tmp_path / "parts.h5", "r") as b:
        for name in ("images", "states"):
            assert a[name].dtype == b[name].dtype and np.array_equal(a[name][()], b[name][()])
            for option in ("chunks", "compression", "shuffle", "fletcher32"):
                assert getattr(a[name], option) == getattr(b[name], option)
        assert b["states"].compression == "lzf" and np.isinf(b["states"][5]).all()


class RecordedDataset:
    """Stands in for an h5py dataset, recording the row ranges written."""

    def __init__(self, rows: int, chunk_rows: int) -> None:
        self.chunks = (chunk_rows, 4)
        self.rows = rows
        self.writes: list[tuple[int, int]] = []

    def __len__(self) -> int:
        return self.rows

    def __setitem__(self, index: slice, value: np.ndarray) -> None:
        assert value.shape == (index.stop - index.start, 4)
        self.writes.append((index.start, index.stop))


def test_filling_rows_writes_one_whole_chunk_at_a_time() -> None:
    dataset = RecordedDataset(rows=10, chunk_rows=4)
    asked: list[int] = []

    def row(i: int) -> np.ndarray:
        asked.append(i)
        return np.zeros(4)

    fill_rows(dataset, row)  # type: ignore[arg-type]
    assert dataset.writes == [(0, 4), (4, 8), (8, 10)]
    assert asked == list(range(10))
