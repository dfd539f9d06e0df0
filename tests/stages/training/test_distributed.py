"""Data-parallel training: each process's share of a batch, scored exactly as in one process; and a
`torchrun` launch of two processes through the command line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import torch

from artifacts.errors import HtmError
from stages.core.config import CpcConfig
from stages.data.datasets import load_frames
from stages.nets.connectivity import Connectivity
from stages.settings.presets import preset_config
from stages.training import distributed
from stages.training.cpc_losses import contrastive_logits
from tests.helpers import CPU, htm_in_process, write_task


def as_process(monkeypatch: pytest.MonkeyPatch, rank: int, world: int) -> None:
    monkeypatch.setenv("RANK", str(rank))
    monkeypatch.setenv("WORLD_SIZE", str(world))


def test_each_process_takes_its_own_equal_share(monkeypatch: pytest.MonkeyPatch) -> None:
    assert distributed.share(8, "--batch-size") == slice(0, 8) and not distributed.is_follower()
    as_process(monkeypatch, 1, 2)
    assert distributed.share(8, "--batch-size") == slice(4, 8) and distributed.is_follower()
    assert distributed.share_of_groups(4, 3, "--contexts-per-batch") == slice(6, 12)
    with pytest.raises(HtmError, match=r"--batch-size \(9\) does not split evenly over 2 processes"):
        distributed.share(9, "--batch-size")


def test_a_share_of_contexts_scores_as_those_contexts_of_the_whole_batch(tiny_pipeline) -> None:
    config = preset_config(CpcConfig, "tiny")
    frames = load_frames(tiny_pipeline.dataset, config.image_size)
    torch.manual_seed(0)
    model = Connectivity(config.image_size, config.z_dim, config.channels)
    c = np.array([0, 1, 1, 0])
    with torch.no_grad():
        whole = contrastive_logits(model, frames, None, config, np.random.default_rng(3), CPU, c)
        second_half = contrastive_logits(
            model, frames, None, config, np.random.default_rng(3), CPU, c, groups=slice(2, 4)
        )
    assert second_half.shape[0] == 2
    assert torch.allclose(second_half, whole[2:], atol=1e-5)


def torchrun(*args: str, store: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("HTM_DEBUG", None)
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2"]
    command += ["-m", "htmcli", *args, "--store", str(store)]
    return subprocess.run(command, capture_output=True, text=True, env=env, timeout=300)


def final_loss(path: str) -> float:
    with h5py.File(path) as f:
        return float(f["epoch_losses"][-1])


@pytest.mark.slow
def test_two_processes_train_the_cvae_one_process_trains_and_it_plans(tiny_pipeline, tmp_path: Path) -> None:
    store = tiny_pipeline.copy_store(tmp_path / "store")
    (store.root / tiny_pipeline.cvae.path.relative_to(tiny_pipeline.root)).unlink()
    trained = torchrun("train-cvae", "--preset", "tiny", "--json", store=store.root)
    assert trained.returncode == 0, trained.stderr
    lines = trained.stdout.strip().splitlines()
    assert len(lines) == 1, "only rank 0 prints its result"
    outcome = json.loads(lines[0])
    assert outcome["id"] == tiny_pipeline.cvae.id and not outcome["cached"]
    single = final_loss(str(tiny_pipeline.cvae.path))
    assert abs(final_loss(outcome["artifact"]) - single) <= 0.02 * abs(single)

    d = tmp_path / "task"
    write_task(d, "--domain", "wall", "--split", "test", "--index", "0")
    images = [f"--{name}={d / name}.png" for name in ("context", "start", "goal")]
    planned = htm_in_process("plan", *images, "--preset", "tiny", "--json", store=store.root)
    assert planned.returncode == 0, planned.stderr
    assert json.loads(planned.stdout)["kind"] == "plan"
    assert htm_in_process("verify", store=store.root).returncode == 0
