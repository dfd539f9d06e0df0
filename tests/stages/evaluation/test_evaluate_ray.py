"""`htm evaluate --executor ray`: each method's tasks in chunks on a local Ray instance, giving the episodes
one process gives."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from tests.helpers import htm, htm_in_process

PER_TASK = ("success", "final_distance", "steps")


def per_task(stdout: str) -> dict[str, np.ndarray]:
    """Each method's per-task results, column by column."""
    with h5py.File(json.loads(stdout)["artifact"]) as f:
        return {
            f"{name} {column}": f[f"methods/{name}/results/{column}"][:]
            for name in ("htm", "inverse")
            for column in PER_TASK
        }


@pytest.mark.slow
def test_evaluating_on_ray_gives_the_episodes_of_one_process(tiny_pipeline, tmp_path: Path) -> None:
    args = ["evaluate", "--preset", "tiny", "--tasks", "3", "--methods", "htm,inverse", "--json"]
    on_ray = htm(*args, "--executor", "ray", store=tiny_pipeline.copy_store(tmp_path / "ray").root)
    alone = htm_in_process(*args, store=tiny_pipeline.copy_store(tmp_path / "alone").root)
    assert on_ray.returncode == 0, on_ray.stderr
    assert json.loads(on_ray.stdout)["id"] == json.loads(alone.stdout)["id"]
    ray_results, alone_results = per_task(on_ray.stdout), per_task(alone.stdout)
    assert all(np.array_equal(ray_results[k], alone_results[k]) for k in alone_results), ray_results
    assert htm_in_process("verify", store=tmp_path / "ray").returncode == 0
