"""`htm collect --executor ray`: the contexts in chunks on a local Ray instance, giving the dataset one
process gives."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from stages.core.ray_session import chunks
from tests.helpers import assert_one_line_error, htm, htm_in_process

FIELDS = ("observations", "actions", "states", "contexts/images", "contexts/params")


def test_chunks_cover_the_indices_in_order_in_near_equal_runs() -> None:
    assert chunks(list(range(7)), 3) == [[0, 1, 2], [3, 4], [5, 6]]
    assert chunks([4, 9], 8) == [[4], [9]]


def test_an_unknown_executor_is_one_line(tmp_path: Path) -> None:
    args = ["collect", "--domain", "wall", "--preset", "tiny", "--executor", "slurm"]
    result = htm_in_process(*args, store=tmp_path / "s")
    assert_one_line_error(result, "unknown --executor 'slurm'; choose one of local, ray")
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_collecting_on_ray_writes_the_dataset_one_process_writes(tmp_path: Path) -> None:
    args = ["collect", "--domain", "maze", "--preset", "tiny", "--json"]
    on_ray = htm(*args, "--executor", "ray", store=tmp_path / "ray")
    alone = htm_in_process(*args, "--workers", "1", store=tmp_path / "alone")
    assert on_ray.returncode == 0, on_ray.stderr
    ray_out, alone_out = json.loads(on_ray.stdout), json.loads(alone.stdout)
    assert ray_out["id"] == alone_out["id"]
    with h5py.File(ray_out["artifact"]) as a, h5py.File(alone_out["artifact"]) as b:
        for name in FIELDS:
            assert np.array_equal(a[name][:], b[name][:]), name
