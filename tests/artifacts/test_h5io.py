import warnings
from pathlib import Path

import h5py
import numpy as np

from artifacts.h5io import write_array


def test_floats_are_stored_as_float32_and_out_of_range_values_become_infinite(tmp_path: Path) -> None:
    with h5py.File(tmp_path / "a.h5", "w") as f, warnings.catch_warnings():
        warnings.simplefilter("error")
        write_array(f, "x", np.array([1e300, -1e300, 1.5]))
    with h5py.File(tmp_path / "a.h5", "r") as f:
        stored = f["x"][()]
    assert stored.dtype == np.float32
    assert stored.tolist() == [np.inf, -np.inf, 1.5]
